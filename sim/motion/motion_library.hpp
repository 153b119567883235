// Scripted maintenance motions, parameterised and randomised from a seed,
// and whole sessions composed of them. Each motion starts and ends in the
// neutral standing pose, so any two blend cleanly.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string_view>

#include "sim/motion/motion.hpp"
#include "sim/motion/rng.hpp"

namespace demtrack::sim {

enum class MotionKind : std::uint8_t {
  idle = 0,         ///< standing with sway
  reach_and_grasp,  ///< reach forward, close the hand on a tool, bring it back
  turn_wrench,      ///< forearm rotations with a closed grip
  press_button,     ///< point and press with the index finger, three times
  climb_and_reach,  ///< alternate overhead reaches for support points, stepping up (the seed
                    ///< paper's experiment)
  finger_tapping,   ///< index to little flexing in turn
  fist_and_open,    ///< close to a fist, open, spread
  pointing,         ///< point at a target in front
};
inline constexpr std::size_t kMotionKindCount = 8;

std::string_view to_string(MotionKind k);
std::optional<MotionKind> motion_kind_from_string(std::string_view name);

/// Motion parameters drawn from `rng`: durations ±25 %, amplitudes ±20 %,
/// the working hand, targets and a small sway.
std::unique_ptr<KeyframeMotion> make_motion(MotionKind kind, Rng& rng);

/// A session of about `duration_s` seconds: motions drawn from `seed`
/// (every kind appears before any repeats), cross-faded over 0.3–0.6 s.
std::unique_ptr<Session> make_session(std::uint64_t seed, double duration_s);

}  // namespace demtrack::sim
