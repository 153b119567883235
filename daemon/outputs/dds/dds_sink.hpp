// The Cyclone DDS output, readable by ROS 2 as it is: per frame a
// tf2_msgs/TFMessage on rt/tf, a sensor_msgs/JointState on
// rt/<station>/joint_states and our demtrack_msgs/DemFrame on
// rt/<station>/dem_frames (ros2_frame_messages.hpp says what each carries),
// in ROS 2's DDS type names (pkg::msg::dds_::T_) and its wire format
// (XCDR1, final types), as rmw_cyclonedds_cpp writes and reads them.
// QoS as a default ROS 2 publisher: reliable, volatile, keep last 10 (tf
// too; tf2's listeners ask for reliable). Every second (frame time) the
// station's announcement (station_announcement.hpp) goes out on
// rt/demtrack/stations: reliable, transient local, keep last 1, keyed by
// the station's name, so a reader that joins later still gets it.
//
// Stamps are CLOCK_REALTIME (cross-host use needs NTP/PTP-disciplined
// hosts); the DEM frame also carries the CLOCK_MONOTONIC frame time.
// The domain is loopback-only unless DdsOptions::interfaces names others
// (dds_domain.hpp). Built only when CMake finds CycloneDDS
// (DEMTRACK_WITH_DDS); otherwise the factory says so.
#pragma once

#include <memory>
#include <string>

#include "daemon/outputs/dds/station_announcement.hpp"
#include "daemon/outputs/frame_sink.hpp"
#include "daemon/outputs/output_options.hpp"
#include "fusion/skeleton.hpp"

namespace demtrack::daemon {

/// The topics (station: a ROS 2 name token, as the configuration checks).
std::string ros2_tf_topic();                                      ///< "rt/tf"
std::string ros2_joint_states_topic(const std::string& station);  ///< "rt/<station>/joint_states"
std::string dem_frames_topic(const std::string& station);         ///< "rt/<station>/dem_frames"
std::string stations_topic();                                     ///< "rt/demtrack/stations"

/// True when this build has the Cyclone DDS output.
bool dds_available();

/// Null and `error` on failure ("built without Cyclone DDS" when not
/// available; Cyclone's message when the domain, a participant, topic or
/// writer cannot be created). `announcement` fills the station's
/// announcement (empty: only the name and the output's own figures).
std::unique_ptr<FrameSink> make_dds_sink(const DdsOptions& options, const skel::Skeleton& skeleton,
                                         std::string& error,
                                         StationAnnouncementSource announcement = {});

}  // namespace demtrack::daemon
