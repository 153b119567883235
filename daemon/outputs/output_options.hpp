// Options of the frame outputs, as the configuration names them
// ([[output.vmc]], [[output.dem_stream]], [[output.dds]]). Every output
// binds to loopback unless the configuration names another address.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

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

/// Cyclone DDS in ROS 2's types: rt/tf, rt/<station>/joint_states,
/// rt/<station>/dem_frames and the station announcement
/// (daemon/outputs/dds/dds_sink.hpp).
struct DdsOptions {
  /// A ROS 2 name token (a letter, then letters, digits, '_'): the topics' middle part.
  std::string station = "station_1";
  std::uint32_t domain = 0;
  double rate_hz = 100;
  /// Network interfaces (names or IPv4 addresses) the domain uses; empty =
  /// loopback only (daemon/outputs/dds/dds_domain.hpp).
  std::vector<std::string> interfaces;
  /// How long the station stays listed (and its participant discovered)
  /// after it falls silent, s (1 … 25).
  double lease_s = 10;
};

}  // namespace demtrack::daemon
