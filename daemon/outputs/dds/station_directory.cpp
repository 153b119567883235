#include "daemon/outputs/dds/station_directory.hpp"

#ifndef DEMTRACK_HAVE_CYCLONEDDS

namespace demtrack::daemon {
bool list_stations(const StationDirectoryOptions&, StationDirectory&, std::string& error) {
  error = "built without Cyclone DDS";
  return false;
}
}  // namespace demtrack::daemon

#else

#include <dds/dds.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <thread>

#include "daemon/outputs/dds/dds_domain.hpp"
#include "daemon/outputs/dds/dds_qos.hpp"
#include "daemon/outputs/dds/dds_sink.hpp"
#include "daemon/outputs/dds/station_announcement_message.hpp"

namespace demtrack::daemon {

namespace {

std::int64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

constexpr std::uint32_t kBatch = 64;

// Takes what arrived: valid samples update the station, a sample without
// data (its writer unregistered or left) removes it.
void take(dds_entity_t reader, std::map<std::string, HeardStation>& heard, StationDirectory& out) {
  void* samples[kBatch] = {};
  dds_sample_info_t info[kBatch];
  for (;;) {
    const dds_return_t n = dds_take(reader, samples, info, kBatch, kBatch);
    if (n <= 0) return;
    for (dds_return_t i = 0; i < n; ++i) {
      const auto& m = *static_cast<const demtrack_msgs_msg_dds__Station_*>(samples[i]);
      if (info[i].valid_data) {
        std::string why;
        if (auto h = heard_station(m, why)) {
          heard[h->name] = std::move(*h);
        } else {
          ++out.ignored;
          out.last_ignored = why;
        }
      }
      // Its writer unregistered or left the domain (taken late, even a
      // sample with data can say so): the station is gone.
      if (info[i].instance_state != DDS_IST_ALIVE && m.name != nullptr) heard.erase(m.name);
    }
    dds_return_loan(reader, samples, n);
  }
}

}  // namespace

bool list_stations(const StationDirectoryOptions& options, StationDirectory& out,
                   std::string& error) {
  if (options.domain > 232) {
    error = "DDS domain " + std::to_string(options.domain) + " out of range 0 … 232";
    return false;
  }
  const auto domain =
      DdsDomain::acquire(options.domain, cyclone_config_xml(options.interfaces, 10.0), error);
  if (!domain) return false;
  const dds_entity_t participant = dds_create_participant(options.domain, nullptr, nullptr);
  if (participant < 0) {
    error = std::string("dds_create_participant: ") + dds_strretcode(participant);
    return false;
  }
  const dds_entity_t topic = dds_create_topic(participant, &demtrack_msgs_msg_dds__Station__desc,
                                              stations_topic().c_str(), nullptr, nullptr);
  dds_qos_t* qos = station_announcement_qos();
  const dds_entity_t reader =
      topic < 0 ? topic : dds_create_reader(participant, topic, qos, nullptr);
  dds_delete_qos(qos);
  if (reader < 0) {
    error = std::string("cannot read ") + stations_topic() + ": " + dds_strretcode(reader);
    dds_delete(participant);
    return false;
  }
  std::map<std::string, HeardStation> heard;
  const auto until = std::chrono::steady_clock::now() +
                     std::chrono::microseconds(static_cast<std::int64_t>(options.listen_s * 1e6));
  while (std::chrono::steady_clock::now() < until) {
    take(reader, heard, out);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  take(reader, heard, out);
  dds_inconsistent_topic_status_t inconsistent{};
  if (dds_get_inconsistent_topic_status(topic, &inconsistent) == DDS_RETCODE_OK)
    out.inconsistent_topics = inconsistent.total_count;
  dds_delete(participant);

  const std::int64_t now = realtime_ns();
  for (auto& [name, h] : heard) {
    const double age_s = static_cast<double>(now - h.stamp_realtime_ns) * 1e-9;
    if (age_s * 1000.0 > h.lease_ms) {
      ++out.expired;
      continue;
    }
    out.stations.push_back({name, std::move(h.announcement), h.output_rate_hz, h.lease_ms, age_s});
  }
  return true;
}

}  // namespace demtrack::daemon

#endif
