// Options of the frame outputs, as the configuration names them
// ([[output.vmc]], [[output.dem_stream]], [[output.dds]]). Every output
// binds to loopback unless the configuration names another address.
#pragma once

#include <cstdint>
#include <string>

namespace demtrack::daemon {

/// VMC protocol over OSC/UDP (daemon/outputs/vmc/vmc_sink.hpp).
struct VmcOptions {
  /// performer: arm, hand and finger bones to a VMC
  /// Performer receiver (port 39539); assistant: hands only (port 39540).
  enum class Mode : std::uint8_t { performer = 0, assistant };
  Mode mode = Mode::performer;
  std::string address = "127.0.0.1";
  std::uint16_t port = 39539;
  double rate_hz = 60;  ///< bundles per second (frames are decimated to this)
};

/// The native DEM stream (client/demtrack_client.hpp documents the format).
struct DemStreamOptions {
  std::string address = "127.0.0.1";  ///< UDP destination (when unix_path is empty)
  std::uint16_t port = 39600;
  std::string unix_path;  ///< a Unix datagram socket path instead of UDP
  double rate_hz = 0;     ///< 0 = every frame
};

/// Cyclone DDS: one topic per station (daemon/outputs/dds/dds_sink.hpp).
struct DdsOptions {
  std::string station = "station_1";  ///< topic "demtrack/<station>/joints"
  std::uint32_t domain = 0;
  double rate_hz = 100;
};

}  // namespace demtrack::daemon
