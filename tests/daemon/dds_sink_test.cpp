// The Cyclone DDS output in one process over loopback: a reader of our
// own types (daemon/outputs/dds/demtrack_msgs.idl) receives the DEM frame
// bit-exact and the station's announcement; the announcement check
// refuses what we would never send; station names are ROS 2 name tokens.
// ROS 2's types are checked from another process with the test's own IDL
// (ros2_wire_test.cpp).
#include "daemon/outputs/dds/dds_sink.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>

#include "daemon/outputs/dds/ros2_name.hpp"
#include "daemon/outputs/dem_stream/dem_stream_sink.hpp"
#include "tests/daemon/output_test_support.hpp"

#ifdef DEMTRACK_HAVE_CYCLONEDDS
#include <dds/dds.h>
#include <unistd.h>

#include <thread>

#include "daemon/outputs/dds/dds_domain.hpp"
#include "daemon/outputs/dds/dds_qos.hpp"
#include "daemon/outputs/dds/station_announcement_message.hpp"
#include "daemon/outputs/dds/station_directory.hpp"
#include "demtrack_msgs.h"
#endif

namespace demtrack::daemon {
namespace {

TEST(DdsTopicNames, FollowRos2) {
  EXPECT_EQ(ros2_tf_topic(), "rt/tf");
  EXPECT_EQ(ros2_joint_states_topic("bay_7"), "rt/bay_7/joint_states");
  EXPECT_EQ(dem_frames_topic("bay_7"), "rt/bay_7/dem_frames");
  EXPECT_EQ(stations_topic(), "rt/demtrack/stations");
}

TEST(Ros2NameToken, LetterFirstThenLettersDigitsSingleUnderscores) {
  EXPECT_TRUE(is_ros2_name_token("station_1"));
  EXPECT_TRUE(is_ros2_name_token("B"));
  EXPECT_TRUE(is_ros2_name_token("bay_7_"));
  EXPECT_FALSE(is_ros2_name_token(""));
  EXPECT_FALSE(is_ros2_name_token("1bay"));
  EXPECT_FALSE(is_ros2_name_token("_bay"));
  EXPECT_FALSE(is_ros2_name_token("bay__7"));
  EXPECT_FALSE(is_ros2_name_token("bay-7"));
  EXPECT_FALSE(is_ros2_name_token("bay/7"));
  EXPECT_FALSE(is_ros2_name_token("bäy"));
}

#ifndef DEMTRACK_HAVE_CYCLONEDDS

TEST(DdsSink, SaysItIsNotBuilt) {
  std::string error;
  EXPECT_FALSE(dds_available());
  EXPECT_EQ(make_dds_sink({}, skel::Skeleton::from_measurements({}), error), nullptr);
  EXPECT_EQ(error, "built without Cyclone DDS");
}

#else

std::uint32_t test_domain() { return 100 + static_cast<std::uint32_t>(::getpid()) % 100; }

// The test's participant joins the domain with the sink's loopback
// configuration, so neither needs a network nor meets other processes.
struct TestParticipant {
  TestParticipant() {
    std::string error;
    domain = DdsDomain::acquire(test_domain(), cyclone_config_xml({}, 2.0), error);
    EXPECT_TRUE(domain) << error;
    participant = dds_create_participant(test_domain(), nullptr, nullptr);
  }
  ~TestParticipant() { dds_delete(participant); }
  dds_entity_t reader(const dds_topic_descriptor_t* type, const std::string& name,
                      dds_qos_t* qos) const {
    const dds_entity_t topic = dds_create_topic(participant, type, name.c_str(), nullptr, nullptr);
    EXPECT_GT(topic, 0) << dds_strretcode(topic);
    const dds_entity_t r = dds_create_reader(participant, topic, qos, nullptr);
    dds_delete_qos(qos);
    EXPECT_GT(r, 0) << dds_strretcode(r);
    return r;
  }
  std::shared_ptr<DdsDomain> domain;
  dds_entity_t participant = 0;
};

TEST(DdsSink, AReaderReceivesTheDemFrameOfEveryJoint) {
  const auto skeleton = skel::Skeleton::from_measurements({});
  DdsOptions o;
  o.station = "bay_3";
  o.domain = test_domain();
  o.rate_hz = 0;
  TestParticipant p;
  ASSERT_GT(p.participant, 0) << dds_strretcode(p.participant);
  const dds_entity_t reader = p.reader(&demtrack_msgs_msg_dds__DemFrame__desc,
                                       dem_frames_topic(o.station), ros2_default_qos());
  std::string error;
  auto sink = make_dds_sink(o, skeleton, error);
  ASSERT_TRUE(sink) << error;
  EXPECT_TRUE(dds_available());

  // Write until the reader has matched and taken one (the match takes a
  // moment); every sample must be exactly its frame.
  void* samples[1] = {nullptr};
  dds_sample_info_t info[1];
  bool got = false;
  for (int attempt = 0; attempt < 300 && !got; ++attempt) {
    const fusion::Frame f = test::random_frame(skeleton, 500 + static_cast<std::uint32_t>(attempt));
    sink->write(f);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    const dds_return_t n = dds_take(reader, samples, info, 1, 1);
    if (n <= 0 || !info[0].valid_data) continue;
    got = true;
    const auto* s = static_cast<const demtrack_msgs_msg_dds__DemFrame_*>(samples[0]);
    EXPECT_STREQ(s->station, "bay_3");
    EXPECT_STREQ(s->header.frame_id, "bay_3/world");
    const fusion::Frame sent = test::random_frame(skeleton, static_cast<std::uint32_t>(s->seq));
    EXPECT_EQ(s->monotonic_ns, sent.t_ns);
    ASSERT_EQ(s->joints._length, skel::kJointCount);
    for (std::size_t j = 0; j < skel::kJointCount; ++j) {
      const auto& d = s->joints._buffer[j];
      EXPECT_EQ(d.index, j);
      if (!sent.joints[j].pose.rot.allFinite()) continue;
      EXPECT_EQ(d.flags, stream_flags(sent.joints[j].flags));
      for (int i = 0; i < 3; ++i) {  // exactly the values sent
        EXPECT_EQ(d.pose[i], sent.joints[j].pose.rot[i]) << j;
        EXPECT_EQ(d.pose[3 + i], sent.joints[j].pose.lin[i]) << j;
        EXPECT_EQ(d.twist[i], sent.joints[j].twist.ang[i]) << j;
        EXPECT_EQ(d.twist[3 + i], sent.joints[j].twist.lin[i]) << j;
        EXPECT_EQ(d.rates[i], sent.joints[j].rates.rot[i]) << j;
        EXPECT_EQ(d.rates[3 + i], sent.joints[j].rates.lin[i]) << j;
      }
    }
  }
  if (samples[0] != nullptr) dds_return_loan(reader, samples, 1);
  EXPECT_TRUE(got) << "no sample within 300 writes";
  const SinkStats st = sink->stats();
  EXPECT_EQ(st.errors, 0u) << st.last_error;
  EXPECT_GE(st.messages, 3 * st.frames);  // tf, joint_states, DEM (+ announcements)
}

TEST(DdsSink, AnnouncesTheStationToALateReader) {
  const auto skeleton = skel::Skeleton::from_measurements({});
  DdsOptions o;
  o.station = "bay_4";
  o.domain = test_domain();
  o.rate_hz = 0;
  o.lease_s = 3;
  std::string error;
  auto sink = make_dds_sink(o, skeleton, error, [] {
    StationAnnouncement a;
    a.user = "trainee_7";
    a.source = "simulated";
    a.frame_rate_hz = 99.5;
    a.frames = 1234;
    a.devices = {{"left_glove", "simulated", 75}, {"right_forearm", "streaming", 100}};
    a.outputs = {"dds domain x"};
    return a;
  });
  ASSERT_TRUE(sink) << error;
  sink->write(test::random_frame(skeleton, 1));  // the first frame announces
  // Transient local: a reader created afterwards still receives it.
  TestParticipant p;
  const dds_entity_t reader =
      p.reader(&demtrack_msgs_msg_dds__Station__desc, stations_topic(), station_announcement_qos());
  void* samples[1] = {nullptr};
  dds_sample_info_t info[1];
  bool got = false;
  for (int attempt = 0; attempt < 300 && !got; ++attempt) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    if (dds_take(reader, samples, info, 1, 1) <= 0 || !info[0].valid_data) continue;
    got = true;
    const auto* s = static_cast<const demtrack_msgs_msg_dds__Station_*>(samples[0]);
    std::string why;
    const auto h = heard_station(*s, why);
    ASSERT_TRUE(h) << why;
    EXPECT_EQ(h->name, "bay_4");
    EXPECT_EQ(h->announcement.user, "trainee_7");
    EXPECT_EQ(h->announcement.source, "simulated");
    EXPECT_EQ(h->announcement.frames, 1234u);
    EXPECT_EQ(h->announcement.frame_rate_hz, 99.5);
    EXPECT_EQ(h->lease_ms, 3000u);
    ASSERT_EQ(h->announcement.devices.size(), 2u);
    EXPECT_EQ(h->announcement.devices[1].slot, "right_forearm");
    EXPECT_EQ(h->announcement.devices[1].state, "streaming");
    EXPECT_EQ(h->announcement.devices[1].rate_hz, 100);
    EXPECT_EQ(h->announcement.outputs, std::vector<std::string>{"dds domain x"});
  }
  if (samples[0] != nullptr) dds_return_loan(reader, samples, 1);
  EXPECT_TRUE(got) << "no announcement within 3 s";
}

TEST(HeardStation, RefusesWhatWeWouldNeverSend) {
  DdsOptions o;
  o.station = "bay_5";
  StationAnnouncement a;
  a.devices = {{"glove", "streaming", 75}};
  StationAnnouncementMessage good(o, a, 1'700'000'000'123'456'789);
  std::string why;
  ASSERT_TRUE(heard_station(good.sample(), why)) << why;
  EXPECT_EQ(heard_station(good.sample(), why)->stamp_realtime_ns, 1'700'000'000'123'456'789);

  const auto refused = [](demtrack_msgs_msg_dds__Station_ m, const std::string& expected) {
    std::string reason;
    EXPECT_FALSE(heard_station(m, reason)) << expected;
    EXPECT_NE(reason.find(expected), std::string::npos) << reason;
  };
  demtrack_msgs_msg_dds__Station_ m = good.sample();
  char bad_name[] = "bay-5";
  m.name = bad_name;
  refused(m, "is not a ROS 2 name token");
  m = good.sample();
  m.name = nullptr;
  refused(m, "is not a ROS 2 name token");
  m = good.sample();
  m.lease_ms = 0;
  refused(m, "lease 0 ms outside 1 … 25 s");
  m = good.sample();
  m.frame_rate_hz = std::numeric_limits<double>::quiet_NaN();
  refused(m, "not finite");
  m = good.sample();
  m.header.stamp.nanosec = 1'000'000'000;
  refused(m, "nanoseconds out of range");
  m = good.sample();
  demtrack_msgs_msg_dds__DeviceState_ inf_device{nullptr, nullptr, -1.0};
  m.devices._buffer = &inf_device;
  refused(m, "device rate");
}

// A foreign writer on rt/demtrack/stations: announcements we would never
// send are ignored and counted, a writer of another type never matches;
// the real station is still listed.
TEST(StationDirectory, IgnoresAndCountsAForeignWritersAnnouncements) {
  const auto skeleton = skel::Skeleton::from_measurements({});
  DdsOptions o;
  o.station = "bay_6";
  o.domain = test_domain();
  o.rate_hz = 0;
  std::string error;
  auto sink = make_dds_sink(o, skeleton, error);
  ASSERT_TRUE(sink) << error;
  sink->write(test::random_frame(skeleton, 1));

  TestParticipant foreign;
  const dds_entity_t topic =
      dds_create_topic(foreign.participant, &demtrack_msgs_msg_dds__Station__desc,
                       stations_topic().c_str(), nullptr, nullptr);
  dds_qos_t* qos = station_announcement_qos();
  const dds_entity_t writer = dds_create_writer(foreign.participant, topic, qos, nullptr);
  dds_delete_qos(qos);
  ASSERT_GT(writer, 0) << dds_strretcode(writer);
  DdsOptions bad;
  bad.station = "intruder";
  StationAnnouncementMessage m(bad, {}, 1);
  demtrack_msgs_msg_dds__Station_ garbage = m.sample();
  garbage.lease_ms = 0xFFFFFFFF;
  ASSERT_EQ(dds_write(writer, &garbage), DDS_RETCODE_OK);
  // Another type under our topic's name, from another participant.
  const dds_entity_t other = dds_create_participant(test_domain(), nullptr, nullptr);
  const dds_entity_t wrong_topic = dds_create_topic(
      other, &demtrack_msgs_msg_dds__DeviceState__desc, stations_topic().c_str(), nullptr, nullptr);
  ASSERT_GT(wrong_topic, 0) << dds_strretcode(wrong_topic);
  const dds_entity_t wrong_writer = dds_create_writer(other, wrong_topic, nullptr, nullptr);
  ASSERT_GT(wrong_writer, 0) << dds_strretcode(wrong_writer);
  char slot[] = "x";
  const demtrack_msgs_msg_dds__DeviceState_ wrong{slot, slot, 1.0};
  EXPECT_EQ(dds_write(wrong_writer, &wrong), DDS_RETCODE_OK);

  StationDirectoryOptions d;
  d.domain = test_domain();
  d.listen_s = 0.5;
  StationDirectory listing;
  ASSERT_TRUE(list_stations(d, listing, error)) << error;
  ASSERT_EQ(listing.stations.size(), 1u);
  EXPECT_EQ(listing.stations[0].name, "bay_6");
  EXPECT_EQ(listing.ignored, 1u);
  EXPECT_NE(listing.last_ignored.find("intruder: lease 4294967295 ms outside"), std::string::npos)
      << listing.last_ignored;
  dds_delete(other);
}

TEST(DdsSink, RejectsAnOutOfRangeDomain) {
  DdsOptions o;
  o.domain = 500;
  std::string error;
  EXPECT_EQ(make_dds_sink(o, skel::Skeleton::from_measurements({}), error), nullptr);
  EXPECT_NE(error.find("out of range"), std::string::npos) << error;
}

TEST(CycloneConfig, LoopbackUnlessInterfacesAreNamed) {
  const std::string lo = cyclone_config_xml({}, 2.5);
  EXPECT_NE(lo.find("<NetworkInterface address=\"127.0.0.1\"/>"), std::string::npos) << lo;
  EXPECT_NE(lo.find("<AllowMulticast>false</AllowMulticast>"), std::string::npos) << lo;
  EXPECT_NE(lo.find("<Peer address=\"127.0.0.1\"/>"), std::string::npos) << lo;
  EXPECT_NE(lo.find("<LeaseDuration>2500 ms</LeaseDuration>"), std::string::npos) << lo;
  const std::string lan = cyclone_config_xml({"eth0", "192.168.1.5"}, 10);
  EXPECT_NE(lan.find("<NetworkInterface name=\"eth0\"/>"), std::string::npos) << lan;
  EXPECT_NE(lan.find("<NetworkInterface address=\"192.168.1.5\"/>"), std::string::npos) << lan;
  EXPECT_EQ(lan.find("AllowMulticast"), std::string::npos) << lan;
  EXPECT_EQ(lan.find("127.0.0.1"), std::string::npos) << lan;
  // Cyclone accepts both (an unknown element would fail the domain).
  std::string error;
  EXPECT_TRUE(DdsDomain::acquire(231, lo, error)) << error;
}

#endif

}  // namespace
}  // namespace demtrack::daemon
