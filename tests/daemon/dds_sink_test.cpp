// The Cyclone DDS output over loopback: a reader in the test receives
// what the sink wrote (station, sequence, time, every joint bit-exact).
#include "daemon/outputs/dds/dds_sink.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>

#include "daemon/outputs/dem_stream/dem_stream_sink.hpp"
#include "tests/daemon/output_test_support.hpp"

#ifdef DEMTRACK_HAVE_CYCLONEDDS
#include <dds/dds.h>
#include <unistd.h>

#include <thread>

#include "dds_joints.h"
#endif

namespace demtrack::daemon {
namespace {

TEST(DdsTopicName, SanitizesTheStation) {
  EXPECT_EQ(dds_topic_name("station-1"), "demtrack/station_1/joints");
  EXPECT_EQ(dds_topic_name("bay_7"), "demtrack/bay_7/joints");
}

#ifndef DEMTRACK_HAVE_CYCLONEDDS

TEST(DdsSink, SaysItIsNotBuilt) {
  std::string error;
  EXPECT_FALSE(dds_available());
  EXPECT_EQ(make_dds_sink({}, skel::Skeleton::from_measurements({}), error), nullptr);
  EXPECT_EQ(error, "built without Cyclone DDS");
}

#else

// Loopback only, no multicast, so the test neither needs a network nor
// meets other processes' participants; a domain of its own per process.
void use_loopback() {
  ::setenv("CYCLONEDDS_URI",
           "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/>"
           "</Interfaces><AllowMulticast>false</AllowMulticast></General><Discovery>"
           "<ParticipantIndex>auto</ParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers>"
           "</Discovery></Domain></CycloneDDS>",
           1);
}

std::uint32_t test_domain() { return 100 + static_cast<std::uint32_t>(::getpid()) % 100; }

TEST(DdsSink, AReaderOnLoopbackReceivesEveryJoint) {
  use_loopback();
  const auto skeleton = skel::Skeleton::from_measurements({});
  DdsOptions o;
  o.station = "bay-3";
  o.domain = test_domain();
  o.rate_hz = 0;

  const dds_entity_t participant = dds_create_participant(o.domain, nullptr, nullptr);
  ASSERT_GT(participant, 0) << dds_strretcode(participant);
  const dds_entity_t topic = dds_create_topic(participant, &demtrack_dds_JointFrame_desc,
                                              dds_topic_name(o.station).c_str(), nullptr, nullptr);
  ASSERT_GT(topic, 0) << dds_strretcode(topic);
  dds_qos_t* qos = dds_create_qos();
  dds_qset_reliability(qos, DDS_RELIABILITY_BEST_EFFORT, 0);
  dds_qset_history(qos, DDS_HISTORY_KEEP_LAST, 1);
  const dds_entity_t reader = dds_create_reader(participant, topic, qos, nullptr);
  dds_delete_qos(qos);
  ASSERT_GT(reader, 0) << dds_strretcode(reader);

  std::string error;
  auto sink = make_dds_sink(o, skeleton, error);
  ASSERT_TRUE(sink) << error;
  EXPECT_TRUE(dds_available());

  // Best effort: write until the reader has matched and taken one (the
  // match takes a moment); every sample must be exactly its frame.
  void* samples[1] = {nullptr};
  dds_sample_info_t info[1];
  bool got = false;
  for (int attempt = 0; attempt < 200 && !got; ++attempt) {
    const fusion::Frame f = test::random_frame(skeleton, 500 + static_cast<std::uint32_t>(attempt));
    sink->write(f);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const dds_return_t n = dds_take(reader, samples, info, 1, 1);
    if (n <= 0 || !info[0].valid_data) continue;
    got = true;
    const auto* s = static_cast<const demtrack_dds_JointFrame*>(samples[0]);
    EXPECT_STREQ(s->station, "bay-3");
    const fusion::Frame sent = test::random_frame(skeleton, static_cast<std::uint32_t>(s->seq));
    EXPECT_EQ(s->t_ns, sent.t_ns);
    ASSERT_EQ(s->joints._length, skel::kJointCount);
    for (std::size_t j = 0; j < skel::kJointCount; ++j) {
      const auto& d = s->joints._buffer[j];
      EXPECT_EQ(d.index, j);
      EXPECT_EQ(d.flags, stream_flags(sent.joints[j].flags));
      EXPECT_EQ(std::memcmp(&d.pose[0], sent.joints[j].pose.rot.data(), 24), 0) << j;
      EXPECT_EQ(std::memcmp(&d.pose[3], sent.joints[j].pose.lin.data(), 24), 0) << j;
      EXPECT_EQ(std::memcmp(&d.twist[0], sent.joints[j].twist.ang.data(), 24), 0) << j;
      EXPECT_EQ(std::memcmp(&d.rates[3], sent.joints[j].rates.lin.data(), 24), 0) << j;
    }
  }
  if (samples[0] != nullptr) dds_return_loan(reader, samples, 1);
  EXPECT_TRUE(got) << "no sample within 200 writes";
  const SinkStats st = sink->stats();
  EXPECT_EQ(st.errors, 0u) << st.last_error;
  EXPECT_EQ(st.frames, st.messages);
  sink.reset();
  dds_delete(participant);
}

TEST(DdsSink, RejectsAnOutOfRangeDomain) {
  DdsOptions o;
  o.domain = 500;
  std::string error;
  EXPECT_EQ(make_dds_sink(o, skel::Skeleton::from_measurements({}), error), nullptr);
  EXPECT_NE(error.find("out of range"), std::string::npos) << error;
}

#endif

}  // namespace
}  // namespace demtrack::daemon
