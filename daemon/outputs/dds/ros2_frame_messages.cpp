#include "daemon/outputs/dds/ros2_frame_messages.hpp"

#ifdef DEMTRACK_HAVE_CYCLONEDDS

#include <cmath>

#include "daemon/outputs/dem_stream/dem_stream_sink.hpp"
#include "fusion/dem_core.hpp"

namespace demtrack::daemon {

namespace {

constexpr const char* kAxes[3] = {"_rx", "_ry", "_rz"};

// Points a Cyclone sequence at our buffer (not released by Cyclone).
template <typename Seq, typename T>
void point_at(Seq& seq, std::vector<T>& buffer) {
  seq._buffer = buffer.data();
  seq._length = static_cast<std::uint32_t>(buffer.size());
  seq._maximum = static_cast<std::uint32_t>(buffer.size());
  seq._release = false;
}

builtin_interfaces_msg_dds__Time_ ros_time(std::int64_t realtime_ns) {
  // ROS 2's Time: seconds (floored) and 0 … 999999999 ns.
  std::int64_t sec = realtime_ns / 1'000'000'000;
  std::int64_t nsec = realtime_ns % 1'000'000'000;
  if (nsec < 0) {
    nsec += 1'000'000'000;
    --sec;
  }
  return {static_cast<std::int32_t>(sec), static_cast<std::uint32_t>(nsec)};
}

bool finite(const dem::DualQuat& s) {
  return s.real.coeffs().allFinite() && s.dual.coeffs().allFinite();
}

}  // namespace

Ros2FrameMessages::Ros2FrameMessages(const std::string& station, const skel::Skeleton& skeleton)
    : station_(station),
      world_frame_(station + "/world"),
      transforms_(skel::kJointCount),
      positions_(3 * skel::kJointCount),
      velocities_(3 * skel::kJointCount),
      dem_joints_(skel::kJointCount) {
  frame_ids_.reserve(skel::kJointCount);
  child_frame_ids_.reserve(skel::kJointCount);
  names_.reserve(3 * skel::kJointCount);
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    const skel::JointInfo& info = skeleton.info(static_cast<skel::JointIndex>(j));
    child_frame_ids_.push_back(station + "/" + std::string(info.name));
    is_root_.push_back(info.parent == skel::kNoParent);
    frame_ids_.push_back(info.parent == skel::kNoParent
                             ? world_frame_
                             : station + "/" + std::string(skeleton.info(info.parent).name));
    for (const char* axis : kAxes) names_.push_back(std::string(info.name) + axis);
  }
  for (std::string& n : names_) name_ptrs_.push_back(n.data());
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    transforms_[j].header.frame_id = frame_ids_[j].data();
    transforms_[j].child_frame_id = child_frame_ids_[j].data();
  }
  point_at(tf_.transforms, transforms_);
  joint_states_.header.frame_id = world_frame_.data();
  point_at(joint_states_.name, name_ptrs_);
  point_at(joint_states_.position, positions_);
  point_at(joint_states_.velocity, velocities_);
  joint_states_.effort = {};
  dem_.header.frame_id = world_frame_.data();
  dem_.station = station_.data();
  point_at(dem_.joints, dem_joints_);
}

void Ros2FrameMessages::fill(const fusion::Frame& frame, std::int64_t realtime_ns) {
  const builtin_interfaces_msg_dds__Time_ stamp = ros_time(realtime_ns);
  joint_states_.header.stamp = stamp;
  dem_.header.stamp = stamp;
  dem_.seq = frame.seq;
  dem_.monotonic_ns = frame.t_ns;
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    const fusion::JointState& s = frame.joints[j];
    const dem::DualQuat& pose = is_root_[j] ? s.world : s.local;

    geometry_msgs_msg_dds__TransformStamped_& t = transforms_[j];
    t.header.stamp = stamp;
    if (finite(pose)) {
      const Eigen::Vector3d p = dem::translation(pose);
      t.transform.translation = {p.x(), p.y(), p.z()};
      t.transform.rotation = {pose.real.x(), pose.real.y(), pose.real.z(), pose.real.w()};
    } else {
      t.transform.translation = {0, 0, 0};
      t.transform.rotation = {0, 0, 0, 1};
    }

    const bool angles_finite = s.pose.rot.allFinite() && s.rates.rot.allFinite();
    for (int i = 0; i < 3; ++i) {
      positions_[3 * j + i] = angles_finite ? s.pose.rot[i] : 0.0;
      velocities_[3 * j + i] = angles_finite ? s.rates.rot[i] : 0.0;
    }

    demtrack_msgs_msg_dds__DemJoint_& d = dem_joints_[j];
    d.index = static_cast<std::uint16_t>(j);
    d.flags = stream_flags(s.flags);
    const Eigen::Vector3d* parts[6] = {&s.pose.rot,  &s.pose.lin,  &s.twist.ang,
                                       &s.twist.lin, &s.rates.rot, &s.rates.lin};
    double* out[3] = {d.pose, d.twist, d.rates};
    bool all_finite = true;
    for (int k = 0; k < 6; ++k) {
      all_finite = all_finite && parts[k]->allFinite();
      for (int i = 0; i < 3; ++i) out[k / 2][(k % 2) * 3 + i] = (*parts[k])[i];
    }
    if (!all_finite) {  // never a NaN on the wire: neutral, flagged invalid
      d = demtrack_msgs_msg_dds__DemJoint_{};
      d.index = static_cast<std::uint16_t>(j);
      d.flags = static_cast<std::uint16_t>(static_cast<unsigned>(fusion::PoseSource::invalid) << 8);
    }
  }
}

}  // namespace demtrack::daemon

#endif
