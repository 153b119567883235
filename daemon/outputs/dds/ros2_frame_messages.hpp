// One fused frame as the samples of the DDS output's three topics, in
// ROS 2's types (ros2_msgs.idl) and our DEM type (demtrack_msgs.idl):
//
//   rt/tf                      tf2_msgs/TFMessage: one TransformStamped per
//                              joint, child "<station>/<joint>" in its parent
//                              "<station>/<parent joint>" (σ_local: translation
//                              m, rotation x y z w); the hips in "<station>/world"
//                              (their world pose: the calibrated world frame,
//                              origin on the floor, the hips at the body's
//                              standing height; fusion/frame.hpp).
//   rt/<station>/joint_states  sensor_msgs/JointState: three entries per joint,
//                              "<joint>_rx", "_ry", "_rz": position = the local
//                              rotation's rotation vector (rad, parent axes),
//                              velocity = its rate (rad/s, d position / dt);
//                              effort empty.
//   rt/<station>/dem_frames    demtrack_msgs/DemFrame: every joint's DEM pose,
//                              twist and rates with the DEM stream's flags.
//
// Stamps: header.stamp is CLOCK_REALTIME of the frame time (cross-host use
// needs NTP/PTP-disciplined clocks); DemFrame.monotonic_ns keeps the frame
// time on the sender's CLOCK_MONOTONIC. A non-finite value never reaches the
// wire: the joint goes out neutral (identity, zero), flagged invalid in the DEM
// frame. The samples point into this object's buffers (valid until the next
// fill()); the frame ids and names are built once.
#pragma once

#ifdef DEMTRACK_HAVE_CYCLONEDDS

#include <cstdint>
#include <string>
#include <vector>

#include "demtrack_msgs.h"
#include "fusion/frame.hpp"
#include "fusion/skeleton.hpp"
#include "ros2_msgs.h"

namespace demtrack::daemon {

class Ros2FrameMessages {
 public:
  Ros2FrameMessages(const std::string& station, const skel::Skeleton& skeleton);
  Ros2FrameMessages(const Ros2FrameMessages&) = delete;
  Ros2FrameMessages& operator=(const Ros2FrameMessages&) = delete;

  /// Fills all three samples from `frame`, stamped `realtime_ns` (CLOCK_REALTIME).
  void fill(const fusion::Frame& frame, std::int64_t realtime_ns);

  const tf2_msgs_msg_dds__TFMessage_& tf() const { return tf_; }
  const sensor_msgs_msg_dds__JointState_& joint_states() const { return joint_states_; }
  const demtrack_msgs_msg_dds__DemFrame_& dem_frame() const { return dem_; }

 private:
  std::string station_;
  std::string world_frame_;
  std::vector<std::string> frame_ids_;        ///< per joint: its parent's frame
  std::vector<std::string> child_frame_ids_;  ///< per joint: "<station>/<joint>"
  std::vector<bool> is_root_;                 ///< no parent: its world pose in "<station>/world"
  std::vector<std::string> names_;            ///< joint_states names
  std::vector<char*> name_ptrs_;
  std::vector<geometry_msgs_msg_dds__TransformStamped_> transforms_;
  std::vector<double> positions_;
  std::vector<double> velocities_;
  std::vector<demtrack_msgs_msg_dds__DemJoint_> dem_joints_;
  tf2_msgs_msg_dds__TFMessage_ tf_{};
  sensor_msgs_msg_dds__JointState_ joint_states_{};
  demtrack_msgs_msg_dds__DemFrame_ dem_{};
};

}  // namespace demtrack::daemon

#endif
