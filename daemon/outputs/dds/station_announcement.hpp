// What a station says about itself on the DDS domain (the DDS output sends
// it every second as demtrack_msgs/Station on rt/demtrack/stations;
// `demtrack stations` lists what it hears). Plain data, filled by the
// station from its status (daemon/station/station.cpp).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace demtrack::daemon {

struct StationAnnouncement {
  struct Device {
    std::string slot;
    std::string state;  ///< DeviceStatus::state ("streaming", "simulated", ...)
    double rate_hz = 0;
  };
  std::string user;
  std::string source;                      ///< "simulated", "live", "replay"
  std::string pipeline_state = "running";  ///< "running", "stalled"
  double frame_rate_hz = 0;                ///< measured over the last second
  std::uint64_t frames = 0;
  std::vector<Device> devices;
  std::vector<std::string> outputs;  ///< FrameSink::name() of every output
};

/// Called on the DDS output's thread about once a second; must be thread-safe.
using StationAnnouncementSource = std::function<StationAnnouncement()>;

}  // namespace demtrack::daemon
