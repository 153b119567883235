// Which way is up in a BVH file. The convention (Blender's and
// MotionBuilder's reading, and what the import assumes) is +Y up, but
// some exporters write +Z up (3ds Max, Z-up pipelines): read as Y-up, the
// actor lies on its back and the arms' roll references point along the
// body. The rest pose cannot tell, since exporters lay bones along any
// axis there (Bandai's every bone along its local X); the motion can: an
// actor stands, sits or walks with the spine above the hips nearly all
// of a clip.
//
// Frames: the file's own axes, and BVH's Y-up frame (sim/bvh/bvh_skeleton.hpp).
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <optional>
#include <string>

#include "sim/bvh/bvh_import.hpp"

namespace demtrack::sim {

struct BvhUp {
  /// The file's axes → the Y-up frame: the shortest turn taking the
  /// file's up axis onto +Y (identity for a Y-up file).
  Eigen::Quaterniond to_y_up = Eigen::Quaterniond::Identity();
  std::string axis = "+Y";  ///< the file's up axis, "+Y", "+Z", "-X", …
};

/// The up axis of `f`: ±Z if the mean direction from joint `lower` (the
/// hips) to joint `upper` (one above them: the chest, the spine) over the
/// frames (at most `samples` of them, evenly spread) lies within ~35° of
/// it and those directions agree (their mean is at least half a unit
/// long); else +Y (a spine along X all clip long is an actor lying, or
/// bones laid along X that the rest alignment stands up).
BvhUp detect_bvh_up(const BvhFile& f, std::size_t lower, std::size_t upper,
                    std::size_t samples = 256);

/// The turn for a named up axis ("y" or "z", either sign, "+z", "-y"…);
/// nullopt for any other text.
std::optional<BvhUp> named_bvh_up(const std::string& axis);

}  // namespace demtrack::sim
