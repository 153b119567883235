// The native DEM stream: sink → client over loopback UDP and a Unix
// datagram socket with bit-exact values, and the client's validation:
// gaps, incomplete frames, duplicates, garbage and wrong versions counted.
#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <filesystem>
#include <random>

#include "client/demtrack_client.hpp"
#include "daemon/outputs/dem_stream/dem_stream_sink.hpp"
#include "tests/daemon/output_test_support.hpp"

namespace demtrack::daemon {
namespace {

using client::Frame;
using client::Reassembler;

bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

void expect_bit_exact(const fusion::Frame& sent, const Frame& got) {
  ASSERT_EQ(got.joints.size(), skel::kJointCount);
  EXPECT_EQ(got.t_ns, sent.t_ns);
  EXPECT_EQ(got.frame_seq, sent.seq);
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    const fusion::JointState& s = sent.joints[j];
    const client::JointRecord& r = got.joints[j];
    EXPECT_EQ(r.index, j);
    EXPECT_EQ(r.flags, stream_flags(s.flags));
    EXPECT_EQ(static_cast<int>(r.source()), static_cast<int>(s.flags.source));
    EXPECT_EQ((r.flags & client::kOrientationValid) != 0, s.flags.orientation_valid);
    EXPECT_EQ((r.flags & client::kLinearVelocityValid) != 0, s.flags.linear_velocity_valid);
    EXPECT_EQ((r.flags & client::kLimitActive) != 0, s.flags.limit_active);
    for (int k = 0; k < 3; ++k) {
      EXPECT_TRUE(same_bits(r.pose[k], s.pose.rot[k])) << j;
      EXPECT_TRUE(same_bits(r.pose[3 + k], s.pose.lin[k])) << j;
      EXPECT_TRUE(same_bits(r.twist[k], s.twist.ang[k])) << j;
      EXPECT_TRUE(same_bits(r.twist[3 + k], s.twist.lin[k])) << j;
      EXPECT_TRUE(same_bits(r.rates[k], s.rates.rot[k])) << j;
      EXPECT_TRUE(same_bits(r.rates[3 + k], s.rates.lin[k])) << j;
      EXPECT_TRUE(same_bits(r.world_position[k], dem::translation(s.world)[k])) << j;
    }
    EXPECT_TRUE(same_bits(r.world_rotation[0], s.world.real.x()));
    EXPECT_TRUE(same_bits(r.world_rotation[3], s.world.real.w()));
  }
}

class DemStreamTest : public ::testing::Test {
 protected:
  skel::Skeleton skeleton_ = skel::Skeleton::from_measurements({});
};

TEST_F(DemStreamTest, UdpDeliversEveryFrameBitExactInPartsBelow1400Bytes) {
  std::string error;
  auto rx = client::Receiver::udp("127.0.0.1", 0, error);
  ASSERT_TRUE(rx) << error;
  DemStreamOptions o;
  o.port = rx->port();
  auto sink = make_dem_stream_sink(o, skeleton_, error);
  ASSERT_TRUE(sink) << error;
  EXPECT_EQ(sink->name(), "dem-stream 127.0.0.1:" + std::to_string(rx->port()));
  for (std::uint32_t i = 0; i < 5; ++i) {
    const fusion::Frame f = test::random_frame(skeleton_, 100 + i);
    sink->write(f);
    Frame got;
    ASSERT_TRUE(rx->next(got, 1000)) << i;
    EXPECT_EQ(got.stream_seq, i);
    expect_bit_exact(f, got);
  }
  const SinkStats s = sink->stats();
  EXPECT_EQ(s.frames, 5u);
  EXPECT_EQ(s.messages, 5u * 11u);  // 61 joints, 6 records per part
  EXPECT_EQ(s.bytes, 5u * (11u * client::kHeaderSize + 61u * client::kRecordSize));
  EXPECT_EQ(s.errors, 0u);
  EXPECT_EQ(rx->stats().frames, 5u);
  EXPECT_EQ(rx->stats().lost_frames, 0u);
  EXPECT_EQ(rx->stats().datagrams, 55u);

  // Every part on the wire is < 1400 bytes.
  std::vector<std::uint8_t> bytes;
  std::vector<std::size_t> ends;
  Frame cf;
  to_stream_frame(test::random_frame(skeleton_, 1), cf);
  client::encode(cf, client::kMaxUdpDatagram, bytes, ends);
  ASSERT_EQ(ends.size(), 11u);
  std::size_t begin = 0;
  for (const std::size_t end : ends) {
    EXPECT_LT(end - begin, client::kMaxUdpDatagram);
    begin = end;
  }
}

TEST_F(DemStreamTest, UnixSocketDeliversWholeFrames) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("demtrack-dem-" + std::to_string(::getpid()) + ".sock"))
                               .string();
  std::string error;
  auto rx = client::Receiver::unix_path(path, error);
  ASSERT_TRUE(rx) << error;
  DemStreamOptions o;
  o.unix_path = path;
  auto sink = make_dem_stream_sink(o, skeleton_, error);
  ASSERT_TRUE(sink) << error;
  const fusion::Frame f = test::random_frame(skeleton_, 42);
  sink->write(f);
  Frame got;
  ASSERT_TRUE(rx->next(got, 1000));
  expect_bit_exact(f, got);
  EXPECT_EQ(sink->stats().messages, 1u);
  EXPECT_EQ(rx->stats().datagrams, 1u);
  rx.reset();
  EXPECT_FALSE(std::filesystem::exists(path));
  // No receiver any more: the send is refused and counted as such (the
  // receiver is "not listening", a state, not an error); nothing throws.
  sink->write(test::random_frame(skeleton_, 43));
  EXPECT_EQ(sink->stats().errors, 0u);
  EXPECT_EQ(sink->stats().refused, 1u);
  EXPECT_TRUE(sink->stats().not_listening);
}

TEST_F(DemStreamTest, NonFiniteJointsGoOutNeutralAndInvalid) {
  fusion::Frame f = test::random_frame(skeleton_, 5);
  f.joints[12].twist.ang.x() = std::nan("");
  Frame cf;
  to_stream_frame(f, cf);
  EXPECT_EQ(cf.joints[12].flags, static_cast<std::uint16_t>(client::Source::invalid) << 8);
  EXPECT_EQ(cf.joints[12].twist[0], 0.0);
  EXPECT_EQ(cf.joints[12].world_rotation[3], 1.0);
  std::vector<std::uint8_t> bytes;
  std::vector<std::size_t> ends;
  client::encode(cf, 0, bytes, ends);
  Reassembler r;
  EXPECT_TRUE(r.feed(bytes.data(), bytes.size())) << r.stats().last_error;
}

TEST_F(DemStreamTest, DecimatesToTheRate) {
  std::string error;
  auto rx = client::Receiver::udp("127.0.0.1", 0, error);
  ASSERT_TRUE(rx) << error;
  DemStreamOptions o;
  o.port = rx->port();
  o.rate_hz = 50;
  auto sink = make_dem_stream_sink(o, skeleton_, error);
  ASSERT_TRUE(sink) << error;
  for (int i = 0; i < 20; ++i) {  // 200 ms at 100 Hz
    fusion::Frame f = test::random_frame(skeleton_, 1);
    f.t_ns = std::int64_t{i} * 10'000'000;
    f.seq = static_cast<std::uint64_t>(i);
    sink->write(f);
  }
  EXPECT_EQ(sink->stats().frames, 10u);
  Frame got;
  std::vector<std::uint64_t> fuser_seqs;
  while (rx->next(got, 200)) fuser_seqs.push_back(got.frame_seq);
  EXPECT_EQ(fuser_seqs, (std::vector<std::uint64_t>{0, 2, 4, 6, 8, 10, 12, 14, 16, 18}));
  EXPECT_EQ(rx->stats().lost_frames, 0u);  // stream_seq has no gaps
}

// ---- the client's reassembly and validation, without sockets ----

struct Parts {
  std::vector<std::uint8_t> bytes;
  std::vector<std::size_t> ends;
  std::vector<std::uint8_t> part(std::size_t i) const {
    const std::size_t b = i == 0 ? 0 : ends[i - 1];
    return {bytes.begin() + static_cast<std::ptrdiff_t>(b),
            bytes.begin() + static_cast<std::ptrdiff_t>(ends[i])};
  }
};

Parts parts_of(const skel::Skeleton& s, std::uint64_t stream_seq) {
  Frame cf;
  to_stream_frame(test::random_frame(s, static_cast<std::uint32_t>(stream_seq)), cf);
  cf.stream_seq = stream_seq;
  Parts p;
  client::encode(cf, client::kMaxUdpDatagram, p.bytes, p.ends);
  return p;
}

bool feed_all(Reassembler& r, const Parts& p) {
  bool done = false;
  for (std::size_t i = 0; i < p.ends.size(); ++i) {
    const auto d = p.part(i);
    done = r.feed(d.data(), d.size());
  }
  return done;
}

TEST_F(DemStreamTest, ReassemblesPartsInAnyOrder) {
  const Parts p = parts_of(skeleton_, 0);
  Reassembler r;
  std::vector<std::size_t> order(p.ends.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = order.size() - 1 - i;
  std::swap(order[2], order[7]);
  for (std::size_t k = 0; k < order.size(); ++k) {
    const auto d = p.part(order[k]);
    EXPECT_EQ(r.feed(d.data(), d.size()), k + 1 == order.size()) << k;
  }
  Frame direct;
  to_stream_frame(test::random_frame(skeleton_, 0), direct);
  ASSERT_EQ(r.frame().joints.size(), direct.joints.size());
  for (std::size_t j = 0; j < direct.joints.size(); ++j) {
    // Bit patterns as integers: bit-exact, and NaN equal to the same NaN.
    const auto& got = r.frame().joints[j].pose;
    const auto& want = direct.joints[j].pose;
    for (std::size_t k = 0; k < got.size(); ++k) {
      EXPECT_EQ(std::bit_cast<std::uint64_t>(got[k]), std::bit_cast<std::uint64_t>(want[k]))
          << j << " " << k;
    }
  }
}

TEST_F(DemStreamTest, CountsGapsIncompleteFramesAndDuplicates) {
  Reassembler r;
  EXPECT_TRUE(feed_all(r, parts_of(skeleton_, 0)));
  EXPECT_TRUE(feed_all(r, parts_of(skeleton_, 1)));
  EXPECT_TRUE(feed_all(r, parts_of(skeleton_, 4)));  // 2 and 3 lost
  EXPECT_EQ(r.stats().lost_frames, 2u);

  const Parts five = parts_of(skeleton_, 5);
  for (std::size_t i = 0; i < 4; ++i) {  // frame 5 only partly
    const auto d = five.part(i);
    EXPECT_FALSE(r.feed(d.data(), d.size()));
  }
  const auto dup = five.part(1);
  EXPECT_FALSE(r.feed(dup.data(), dup.size()));
  EXPECT_EQ(r.stats().stale, 1u);
  EXPECT_TRUE(feed_all(r, parts_of(skeleton_, 6)));
  EXPECT_EQ(r.stats().incomplete_frames, 1u);
  EXPECT_EQ(r.stats().lost_frames, 3u);  // + frame 5
  EXPECT_EQ(r.frame().stream_seq, 6u);

  // A late part of an old frame.
  const auto late = five.part(5);
  EXPECT_FALSE(r.feed(late.data(), late.size()));
  EXPECT_EQ(r.stats().stale, 2u);
  EXPECT_EQ(r.stats().frames, 4u);

  // The sender restarts at 0.
  EXPECT_TRUE(feed_all(r, parts_of(skeleton_, 0)));
  EXPECT_EQ(r.stats().restarts, 1u);
  EXPECT_EQ(r.stats().frames, 5u);
}

TEST_F(DemStreamTest, RejectsGarbageWrongVersionsAndBrokenLengths) {
  Reassembler r;
  std::mt19937 rng(3);
  std::vector<std::uint8_t> junk(300);
  for (auto& b : junk) b = static_cast<std::uint8_t>(rng());
  junk[0] = 'X';
  EXPECT_FALSE(r.feed(junk.data(), junk.size()));
  EXPECT_FALSE(r.feed(junk.data(), 3));
  EXPECT_EQ(r.stats().bad_magic, 2u);

  const Parts p = parts_of(skeleton_, 0);
  auto d = p.part(0);
  d[4] = 2;  // version 2
  EXPECT_FALSE(r.feed(d.data(), d.size()));
  EXPECT_EQ(r.stats().bad_version, 1u);
  EXPECT_EQ(r.stats().last_error, "unsupported version 2");

  d = p.part(0);
  d[8] = 200;  // record size
  EXPECT_FALSE(r.feed(d.data(), d.size()));
  EXPECT_EQ(r.stats().bad_version, 2u);

  d = p.part(0);
  EXPECT_FALSE(r.feed(d.data(), d.size() - 1));  // truncated
  d.push_back(0);
  EXPECT_FALSE(r.feed(d.data(), d.size()));  // padded
  d = p.part(0);
  d[12] = 20;  // part index ≥ part count
  EXPECT_FALSE(r.feed(d.data(), d.size()));
  d = p.part(0);
  d[40] = 60;  // first record + records > joint count
  EXPECT_FALSE(r.feed(d.data(), d.size()));
  EXPECT_EQ(r.stats().bad_length, 4u);

  d = p.part(0);
  const double nan = std::nan("");
  std::memcpy(d.data() + client::kHeaderSize + 8, &nan, 8);
  EXPECT_FALSE(r.feed(d.data(), d.size()));
  EXPECT_EQ(r.stats().bad_values, 1u);
  EXPECT_EQ(r.stats().frames, 0u);

  // After all that the genuine frame still goes through.
  EXPECT_TRUE(feed_all(r, p));
}

TEST(DemStreamClient, JointNamesMatchTheSkeleton) {
  ASSERT_EQ(client::kJointCount, skel::kJointCount);
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    EXPECT_EQ(client::kJointNames[j], skel::joint_name(static_cast<skel::JointIndex>(j)));
  }
}

TEST(DemStreamFactory, RejectsBadAddressesAndPaths) {
  const auto s = skel::Skeleton::from_measurements({});
  std::string error;
  DemStreamOptions o;
  o.address = "999.1.1.1";
  EXPECT_EQ(make_dem_stream_sink(o, s, error), nullptr);
  EXPECT_NE(error.find("bad address"), std::string::npos) << error;
  o = {};
  o.unix_path = std::string(200, 'x');
  EXPECT_EQ(make_dem_stream_sink(o, s, error), nullptr);
  EXPECT_NE(error.find("bad Unix socket path"), std::string::npos) << error;
  EXPECT_EQ(client::Receiver::udp("nonsense", 0, error), nullptr);
  EXPECT_EQ(error, "bad IPv4 address 'nonsense'");
}

}  // namespace
}  // namespace demtrack::daemon
