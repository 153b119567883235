// The stations on a DDS domain, as `demtrack stations` lists them: joins
// the domain (loopback unless interfaces are named, dds_domain.hpp),
// listens to rt/demtrack/stations for a while and keeps every station
// whose writer is still there and whose newest announcement is younger
// than its lease. A stopped daemon's writer leaves the domain at once; a
// killed or hung one is dropped when its lease runs out (≤ 25 s).
//
// Bad input: an announcement we would never send (heard_station()) is
// ignored and counted with its reason; a foreign writer of another type on
// the topic is never matched (counted as inconsistent topics when Cyclone
// reports them); undecodable samples never leave Cyclone.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "daemon/outputs/dds/station_announcement.hpp"

namespace demtrack::daemon {

struct StationDirectoryOptions {
  std::uint32_t domain = 0;
  std::vector<std::string> interfaces;  ///< empty: loopback only
  double listen_s = 1.5;                ///< how long to listen
};

struct ListedStation {
  std::string name;
  StationAnnouncement announcement;
  double output_rate_hz = 0;
  std::uint32_t lease_ms = 0;
  double age_s = 0;  ///< since its newest announcement was sent (sender's clock)
};

struct StationDirectory {
  std::vector<ListedStation> stations;    ///< by name
  std::uint64_t ignored = 0;              ///< announcements refused
  std::string last_ignored;               ///< the newest refusal's reason
  std::uint64_t expired = 0;              ///< stations dropped: lease run out
  std::uint64_t inconsistent_topics = 0;  ///< writers of another type on the topic
};

/// False with `error` when the domain cannot be joined ("built without
/// Cyclone DDS" in a build without it).
bool list_stations(const StationDirectoryOptions& options, StationDirectory& out,
                   std::string& error);

}  // namespace demtrack::daemon
