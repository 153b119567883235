#include "devices/pipeline/pipeline_config.hpp"

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <set>
#include <string_view>
#include <utility>

namespace demtrack {

namespace {

using skel::BodyJoint;
using skel::HandJoint;
using skel::Side;

struct SegmentJoint {
  std::string_view segment;
  std::optional<skel::JointIndex> joint;
};

// Profile segment names (device_profile.cpp) → skeleton joints. A joint's
// rotation is that of the segment it carries: the upper arm segment hangs
// from the shoulder ball joint, the hand from the wrist, the pelvis is the
// hips (root). The skeleton stops at the chest: no head joint.
const std::array<SegmentJoint, 12> kSegmentJoints{{
    {"pelvis", skel::joint(BodyJoint::hips)},
    {"spine", skel::joint(BodyJoint::spine)},
    {"chest", skel::joint(BodyJoint::chest)},
    {"head", std::nullopt},
    {"left_shoulder", skel::joint(BodyJoint::left_shoulder)},
    {"left_upper_arm", skel::joint(BodyJoint::left_upper_arm)},
    {"left_forearm", skel::joint(BodyJoint::left_forearm)},
    {"left_hand", skel::joint(Side::left, HandJoint::wrist)},
    {"right_shoulder", skel::joint(BodyJoint::right_shoulder)},
    {"right_upper_arm", skel::joint(BodyJoint::right_upper_arm)},
    {"right_forearm", skel::joint(BodyJoint::right_forearm)},
    {"right_hand", skel::joint(Side::right, HandJoint::wrist)},
}};

bool is_known_segment(std::string_view segment) {
  for (const SegmentJoint& s : kSegmentJoints) {
    if (s.segment == segment) return true;
  }
  return false;
}

bool is_known_codec(std::string_view codec) {
  for (const std::string_view c : known_codecs()) {
    if (c == codec) return true;
  }
  return false;
}

std::string known_codec_list() {
  std::string s;
  for (const std::string_view c : known_codecs()) s += (s.empty() ? "" : ", ") + std::string(c);
  return s;
}

std::string_view side_name(Side s) { return s == Side::left ? "left" : "right"; }

std::string slot_prefix(const std::string& slot) { return "slot '" + slot + "': "; }

}  // namespace

std::optional<skel::JointIndex> segment_joint(std::string_view segment) {
  for (const SegmentJoint& s : kSegmentJoints) {
    if (s.segment == segment) return s.joint;
  }
  return std::nullopt;
}

std::optional<Side> glove_side(const DeviceProfile& profile) {
  if (!profile.glove_5dt) return std::nullopt;
  return profile.glove_5dt->hand == Hand::left ? Side::left : Side::right;
}

std::optional<fusion::FuserConfig> build_fuser_config(const PipelineConfig& config,
                                                      std::string& error) {
  if (config.output_period_ns < kMinOutputPeriodNs ||
      config.output_period_ns > kMaxOutputPeriodNs) {
    error = "output_period_ns " + std::to_string(config.output_period_ns) +
            " is outside 1000000 .. 1000000000 (1 ms .. 1 s)";
    return std::nullopt;
  }
  if (config.output_delay_ns < 0 || config.output_delay_ns > kMaxOutputPeriodNs) {
    error = "output_delay_ns " + std::to_string(config.output_delay_ns) +
            " is outside 0 .. 1000000000 (0 .. 1 s)";
    return std::nullopt;
  }
  if (const auto why = skel::validate(config.body)) {
    error = "body measurements: " + *why;
    return std::nullopt;
  }

  fusion::FuserConfig fc;
  fc.body = config.body;
  fc.degrade = config.degrade;
  fc.joint_limits = config.joint_limits;
  fc.joint_heading_constraints = config.joint_heading;

  std::set<std::string> slots;
  // Who drives each joint / glove side already, for the error message.
  std::array<std::optional<std::pair<std::string, int>>, skel::kJointCount> driven_by;
  std::array<std::optional<std::string>, 2> glove_of_side;

  for (std::size_t i = 0; i < config.devices.size(); ++i) {
    const PipelineDevice& d = config.devices[i];
    if (d.slot.empty()) {
      error =
          "device " + std::to_string(i) + " (profile '" + d.profile.name + "'): empty slot name";
      return std::nullopt;
    }
    const std::string at = slot_prefix(d.slot);
    if (!slots.insert(d.slot).second) {
      error = at + "configured twice; slot names must be unique";
      return std::nullopt;
    }
    if (!is_known_codec(d.profile.codec)) {
      error = at + "unknown codec '" + d.profile.codec + "' (known: " + known_codec_list() + ")";
      return std::nullopt;
    }
    if (d.profile.codec == "5dt-ultra" && !d.profile.glove_5dt) {
      error = at + "codec 5dt-ultra needs the profile's [glove_5dt] options (hand, sensors)";
      return std::nullopt;
    }

    std::set<int> sensors;
    for (const ImuChannel& ch : d.profile.imus) {
      const std::string imu = "imu sensor " + std::to_string(int{ch.sensor});
      if (!sensors.insert(ch.sensor).second) {
        error = at + imu + " is listed twice";
        return std::nullopt;
      }
      if (!is_known_segment(ch.segment)) {
        error = at + imu + " on unknown segment '" + ch.segment + "'";
        return std::nullopt;
      }
      const auto joint = segment_joint(ch.segment);
      if (!joint) {
        error = at + imu + " on segment '" + ch.segment + "', which the skeleton has no joint for";
        return std::nullopt;
      }
      if (const auto& other = driven_by[*joint]) {
        error = at + imu + " on segment '" + ch.segment + "', already driven by slot '" +
                other->first + "' imu sensor " + std::to_string(other->second);
        return std::nullopt;
      }
      driven_by[*joint] = std::make_pair(d.slot, int{ch.sensor});

      fusion::ImuBinding b;
      b.device_id = d.slot;
      b.sensor = ch.sensor;
      b.segment = *joint;
      // AxisMap::matrix() is R_segment_sensor (v_segment = M v_sensor), the
      // same direction as ImuBinding::nominal_sensor_to_segment: it maps
      // sensor-frame vectors into the segment frame. A signed permutation
      // with det +1 is an exact rotation, so the quaternion is exact too.
      b.nominal_sensor_to_segment = Eigen::Quaterniond(ch.axes.matrix()).normalized();
      fc.imus.push_back(std::move(b));
    }

    if (const auto side = glove_side(d.profile)) {
      auto& owner = glove_of_side[static_cast<std::size_t>(*side)];
      if (owner) {
        error = at + "a glove for the " + std::string(side_name(*side)) +
                " hand is already configured in slot '" + *owner + "'";
        return std::nullopt;
      }
      owner = d.slot;
      fc.gloves.push_back(fusion::GloveBinding{d.slot, *side});
    }
  }

  if (config.body_calibration && config.body_calibration->imus.size() != fc.imus.size()) {
    error = "body_calibration has " + std::to_string(config.body_calibration->imus.size()) +
            " imus, expected " + std::to_string(fc.imus.size()) +
            " (one per IMU channel of the devices, in order)";
    return std::nullopt;
  }
  if (config.body_calibration) {
    // A calibration file is outside input: a NaN or a zero quaternion in
    // it would reach every frame.
    for (std::size_t i = 0; i < fc.imus.size(); ++i) {
      const fusion::BodyCalibration::Imu& c = config.body_calibration->imus[i];
      const double n = c.segment_to_sensor.norm();
      if (!std::isfinite(c.heading) || !c.segment_to_sensor.coeffs().allFinite() ||
          std::abs(n - 1.0) > 1e-6) {
        error = "body_calibration imu " + std::to_string(i) + " (slot '" + fc.imus[i].device_id +
                "' imu sensor " + std::to_string(int{fc.imus[i].sensor}) +
                "): expected a finite heading and a unit segment_to_sensor quaternion";
        return std::nullopt;
      }
    }
  }
  return fc;
}

}  // namespace demtrack
