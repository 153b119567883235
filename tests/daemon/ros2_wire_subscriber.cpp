// An independent ROS 2-style subscriber: ROS 2's message types compiled
// from the test's own IDL (tests/daemon/ros2_idl/, one file per message as
// ROS 2 lays them out) and nothing of demtrack. It subscribes as a default
// rclcpp subscription would (reliable, volatile, keep last 10, XCDR1
// only, the ROS 2 DDS type names) to rt/tf and rt/<station>/joint_states
// of every station named, and checks each sample: frame ids and joint
// names of that station only, finite values, unit quaternions, and the
// stamp within 50 ms of this host's CLOCK_REALTIME when it arrives.
//
//   ros2_wire_subscriber DOMAIN SAMPLES MEDIAN_MS STATION...
// MEDIAN_MS: the bound on the median stamp error (50; more under sanitizers).
// Prints one line per station; exit 0 when every station sent SAMPLES of
// each topic within 10 s and every sample passed, 1 otherwise.
#include <dds/dds.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "sensor_msgs/msg/JointState.h"
#include "tf2_msgs/msg/TFMessage.h"

namespace {

// Loopback only, no multicast, unicast discovery on 127.0.0.1: written
// here, not taken from the daemon.
const char* kLoopback =
    "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface "
    "address=\"127.0.0.1\"/></Interfaces><AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>31"
    "</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery>"
    "</Domain></CycloneDDS>";

double now_realtime_s() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

double stamp_s(const builtin_interfaces_msg_dds__Time_& t) {
  return static_cast<double>(t.sec) + static_cast<double>(t.nanosec) * 1e-9;
}

bool starts_with(const char* s, const std::string& prefix) {
  return s != nullptr && std::string(s).rfind(prefix, 0) == 0;
}

// Stamp error = |arrival on CLOCK_REALTIME − stamp|: the median must be
// within the bound given (50 ms) and none beyond 2 s (a CLOCK_MONOTONIC stamp would be off
// by the host's uptime; a loaded build machine delays single frames).
struct StationResult {
  int tf = 0;
  int joint_states = 0;
  std::vector<double> stamp_errors_ms;
  std::vector<std::string> failures;
  void fail(const std::string& f) {
    if (failures.size() < 5) failures.push_back(f);
  }
  void stamp(const builtin_interfaces_msg_dds__Time_& t) {
    if (t.nanosec >= 1000000000u) fail("nanosec out of range");
    const double e = std::abs(now_realtime_s() - stamp_s(t)) * 1e3;
    stamp_errors_ms.push_back(e);
    if (e > 2000) fail("stamp " + std::to_string(e) + " ms from the wall clock");
  }
  double median_ms() {
    if (stamp_errors_ms.empty()) return 0;
    std::nth_element(
        stamp_errors_ms.begin(),
        stamp_errors_ms.begin() + static_cast<std::ptrdiff_t>(stamp_errors_ms.size() / 2),
        stamp_errors_ms.end());
    return stamp_errors_ms[stamp_errors_ms.size() / 2];
  }
  double worst_ms() const {
    return stamp_errors_ms.empty()
               ? 0
               : *std::max_element(stamp_errors_ms.begin(), stamp_errors_ms.end());
  }
};

dds_qos_t* rclcpp_default_qos() {
  dds_qos_t* q = dds_create_qos();
  dds_qset_reliability(q, DDS_RELIABILITY_RELIABLE, DDS_MSECS(100));
  dds_qset_durability(q, DDS_DURABILITY_VOLATILE);
  dds_qset_history(q, DDS_HISTORY_KEEP_LAST, 10);
  const dds_data_representation_id_t xcdr1 = DDS_DATA_REPRESENTATION_XCDR1;
  dds_qset_data_representation(q, 1, &xcdr1);
  return q;
}

dds_entity_t reader(dds_entity_t participant, const dds_topic_descriptor_t* type,
                    const std::string& name) {
  const dds_entity_t topic = dds_create_topic(participant, type, name.c_str(), nullptr, nullptr);
  dds_qos_t* q = rclcpp_default_qos();
  const dds_entity_t r = topic < 0 ? topic : dds_create_reader(participant, topic, q, nullptr);
  dds_delete_qos(q);
  if (r < 0) std::fprintf(stderr, "cannot read %s: %s\n", name.c_str(), dds_strretcode(r));
  return r;
}

void check_tf(const tf2_msgs_msg_dds__TFMessage_& m, std::map<std::string, StationResult>& out) {
  if (m.transforms._length == 0) return;
  // Whose message: the first child's prefix; every transform must share it.
  const std::string first =
      m.transforms._buffer[0].child_frame_id ? m.transforms._buffer[0].child_frame_id : "";
  const std::string station = first.substr(0, first.find('/'));
  auto it = out.find(station);
  if (it == out.end()) return;  // another publisher's tf
  StationResult& r = it->second;
  ++r.tf;
  const std::string prefix = station + "/";
  std::set<std::string> children;
  bool hips_in_world = false, forearm_in_upper_arm = false;
  for (std::uint32_t i = 0; i < m.transforms._length; ++i) {
    const auto& t = m.transforms._buffer[i];
    if (!starts_with(t.child_frame_id, prefix) || !starts_with(t.header.frame_id, prefix)) {
      r.fail(std::string("a transform of another station: ") +
             (t.header.frame_id ? t.header.frame_id : "") + " -> " +
             (t.child_frame_id ? t.child_frame_id : ""));
      continue;
    }
    children.insert(t.child_frame_id);
    r.stamp(t.header.stamp);
    const auto& tr = t.transform;
    const double v[7] = {tr.translation.x, tr.translation.y, tr.translation.z, tr.rotation.x,
                         tr.rotation.y,    tr.rotation.z,    tr.rotation.w};
    for (const double x : v) {
      if (!std::isfinite(x)) r.fail(std::string("non-finite value in ") + t.child_frame_id);
    }
    const double n2 = v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6];
    if (std::abs(n2 - 1) > 1e-6) r.fail(std::string("rotation not unit in ") + t.child_frame_id);
    const std::string child(t.child_frame_id), parent(t.header.frame_id);
    if (child == prefix + "hips" && parent == prefix + "world") hips_in_world = true;
    if (child == prefix + "left_forearm" && parent == prefix + "left_upper_arm")
      forearm_in_upper_arm = true;
  }
  if (children.size() != m.transforms._length) r.fail("a child frame twice in one message");
  if (!hips_in_world) r.fail("no hips in <station>/world");
  if (!forearm_in_upper_arm) r.fail("no left_forearm in left_upper_arm");
}

void check_joint_states(const sensor_msgs_msg_dds__JointState_& m, const std::string& station,
                        StationResult& r) {
  ++r.joint_states;
  r.stamp(m.header.stamp);
  if (!starts_with(m.header.frame_id, station + "/"))
    r.fail("joint_states frame_id of another station");
  const std::uint32_t n = m.name._length;
  if (n == 0 || m.position._length != n || m.velocity._length != n) {
    r.fail("name, position and velocity differ in length");
    return;
  }
  if (m.effort._length != 0 && m.effort._length != n) r.fail("effort of another length");
  std::set<std::string> names;
  for (std::uint32_t i = 0; i < n; ++i) {
    if (m.name._buffer[i] == nullptr) continue;
    names.insert(m.name._buffer[i]);
    if (!std::isfinite(m.position._buffer[i]) || !std::isfinite(m.velocity._buffer[i]))
      r.fail(std::string("non-finite value of ") + m.name._buffer[i]);
  }
  if (names.size() != n) r.fail("joint names missing or repeated");
  for (const char* expected : {"left_forearm_rx", "right_index_distal_rz", "hips_ry"}) {
    if (names.count(expected) == 0) r.fail(std::string("no joint ") + expected);
  }
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 5) {
    std::fprintf(stderr, "usage: ros2_wire_subscriber DOMAIN SAMPLES MEDIAN_MS STATION...\n");
    return 1;
  }
  const auto domain = static_cast<dds_domainid_t>(std::strtol(argv[1], nullptr, 10));
  const int wanted = static_cast<int>(std::strtol(argv[2], nullptr, 10));
  const double median_bound_ms = std::strtod(argv[3], nullptr);
  const dds_entity_t d = dds_create_domain(domain, kLoopback);
  const dds_entity_t participant = dds_create_participant(domain, nullptr, nullptr);
  if (d < 0 || participant < 0) {
    std::fprintf(stderr, "cannot join domain %u\n", domain);
    return 1;
  }
  std::map<std::string, StationResult> results;
  std::map<std::string, dds_entity_t> joint_readers;
  for (int i = 4; i < argc; ++i) {
    results[argv[i]] = {};
    joint_readers[argv[i]] = reader(participant, &sensor_msgs_msg_dds__JointState__desc,
                                    std::string("rt/") + argv[i] + "/joint_states");
    if (joint_readers[argv[i]] < 0) return 1;
  }
  const dds_entity_t tf = reader(participant, &tf2_msgs_msg_dds__TFMessage__desc, "rt/tf");
  if (tf < 0) return 1;

  const auto done = [&] {
    for (const auto& [name, r] : results) {
      if (r.tf < wanted || r.joint_states < wanted) return false;
    }
    return true;
  };
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  void* samples[16] = {};
  dds_sample_info_t info[16];
  while (!done() && std::chrono::steady_clock::now() < until) {
    // Taken as they arrive, so the stamp is compared with the arrival time.
    for (dds_return_t n = 0; (n = dds_take(tf, samples, info, 16, 16)) > 0;) {
      for (dds_return_t i = 0; i < n; ++i) {
        if (info[i].valid_data)
          check_tf(*static_cast<const tf2_msgs_msg_dds__TFMessage_*>(samples[i]), results);
      }
      dds_return_loan(tf, samples, n);
    }
    for (auto& [name, r] : joint_readers) {
      for (dds_return_t n = 0; (n = dds_take(r, samples, info, 16, 16)) > 0;) {
        for (dds_return_t i = 0; i < n; ++i) {
          if (info[i].valid_data)
            check_joint_states(*static_cast<const sensor_msgs_msg_dds__JointState_*>(samples[i]),
                               name, results[name]);
        }
        dds_return_loan(r, samples, n);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  bool ok = true;
  for (auto& [name, r] : results) {
    const double worst = r.worst_ms();
    const double median = r.median_ms();
    if (median > median_bound_ms) r.fail("median stamp error " + std::to_string(median) + " ms");
    std::printf("%s: tf %d joint_states %d stamp error median %.1f ms worst %.1f ms\n",
                name.c_str(), r.tf, r.joint_states, median, worst);
    for (const auto& f : r.failures) std::printf("%s: FAIL %s\n", name.c_str(), f.c_str());
    ok = ok && r.failures.empty() && r.tf >= wanted && r.joint_states >= wanted;
  }
  dds_delete(d);
  return ok ? 0 : 1;
}
