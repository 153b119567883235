// StationAnnouncement ↔ demtrack_msgs/Station (demtrack_msgs.idl): the
// sample the DDS output sends, and the check a reader applies to what it
// hears (a foreign writer on rt/demtrack/stations can send anything).
#pragma once

#ifdef DEMTRACK_HAVE_CYCLONEDDS

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "daemon/outputs/dds/station_announcement.hpp"
#include "daemon/outputs/output_options.hpp"
#include "demtrack_msgs.h"

namespace demtrack::daemon {

/// The sample for `a` from the output `o`, stamped `realtime_ns`; points
/// into this object (keep it alive while writing).
class StationAnnouncementMessage {
 public:
  StationAnnouncementMessage(const DdsOptions& o, const StationAnnouncement& a,
                             std::int64_t realtime_ns);
  StationAnnouncementMessage(const StationAnnouncementMessage&) = delete;
  StationAnnouncementMessage& operator=(const StationAnnouncementMessage&) = delete;
  const demtrack_msgs_msg_dds__Station_& sample() const { return sample_; }

 private:
  DdsOptions options_;
  StationAnnouncement a_;
  std::string frame_id_;
  std::vector<demtrack_msgs_msg_dds__DeviceState_> devices_;
  std::vector<char*> outputs_;
  demtrack_msgs_msg_dds__Station_ sample_{};
};

/// A station as a reader heard it.
struct HeardStation {
  std::string name;
  StationAnnouncement announcement;
  double output_rate_hz = 0;
  std::uint32_t lease_ms = 0;
  std::int64_t stamp_realtime_ns = 0;  ///< when it was sent (the sender's CLOCK_REALTIME)
};

/// The station in `m`, or nullopt with `why` when it is not one we would
/// send: a name that is no ROS 2 name token, a lease outside 1 … 25 s,
/// non-finite or negative rates, a stamp's nanoseconds ≥ 10⁹, missing strings.
std::optional<HeardStation> heard_station(const demtrack_msgs_msg_dds__Station_& m,
                                          std::string& why);

}  // namespace demtrack::daemon

#endif
