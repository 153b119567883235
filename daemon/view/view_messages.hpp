// The messages the view sends its page over the WebSocket, as compact
// JSON text (one object per message, "type" first). Numbers are written
// with a fixed number of decimals, so the same frame gives the same bytes.
//
//   {"type":"scene", ...}   once per connection: the skeleton to draw
//   {"type":"frame", ...}   at the view's rate: every joint's world pose
//   {"type":"status","status":{...}}  the status JSON, a few times a second
//
// Frames: "t" (s, the frame's CLOCK_MONOTONIC time), "seq", and "j", one
// array per joint in the skeleton's order:
//   [px, py, pz,  qx, qy, qz, qw,  state,  ex, ey, ez,  rx, ry, rz]
// p: the joint's origin in the calibrated world frame (m, +y forward,
// +z up, origin on the floor below the hips, which stand at the scene's
// hips_height); q: σ_world's rotation; state: see
// ViewJointState; e: the DEM rotation e₁ of σ_local (rad); r: its rate
// ė₁ (rad/s).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "fusion/frame.hpp"
#include "fusion/skeleton.hpp"

namespace demtrack::daemon {

/// The colour classes of the page, from a joint's flags.
enum class ViewJointState : std::uint8_t {
  tracked = 0,  ///< live data (exact, interpolated, predicted)
  held,
  decaying,
  invalid,
  limit,  ///< tracked, but a joint limit changed the rotation this frame
  fixed,  ///< not tracked by design (the rest pose)
};
ViewJointState view_joint_state(const fusion::JointFlags& flags);

/// {"type":"scene","height":H,"hips_height":h,"joints":[{"name","parent","rest":[x,y,z]}...]}
/// (parent -1 for the root; rest: rest offset in the parent frame, m; h:
/// skel::standing_hips_height, where the frames put the hips).
std::string encode_scene(const skel::Skeleton& skeleton);

/// One frame message (see above).
std::string encode_frame(const fusion::Frame& frame);

/// {"type":"status","status":<status_json>} (status_json: a JSON object).
std::string encode_status(std::string_view status_json);

}  // namespace demtrack::daemon
