// The simulated link: receive times (latency, order), sequence numbers,
// and seeded corruption.
#include <gtest/gtest.h>

#include <array>

#include "sim/devices/sim_device_link.hpp"

namespace demtrack::sim {
namespace {

TEST(SimLink, LatencyWithinItsRangeAndOrderKept) {
  SimLink link("usb:2639:0003:sn=T", Transport::usb, PacketKind::usb_in, 1'000'000'000,
               {0.3e-3, 1.5e-3}, 5);
  std::int64_t last = 0;
  for (int i = 0; i < 1000; ++i) {
    const double t = i * 0.01;
    Packet p = link.make(t, 0.0, {1, 2, 3});
    EXPECT_EQ(p.device_id, "usb:2639:0003:sn=T");
    EXPECT_EQ(p.kind, PacketKind::usb_in);
    const std::int64_t sample_ns = 1'000'000'000 + to_ns(t);
    EXPECT_GE(p.t_ns - sample_ns, 300'000 - 1);
    EXPECT_LE(p.t_ns - sample_ns, 1'500'000 + 1);
    EXPECT_GT(p.t_ns, last);
    last = p.t_ns;
  }
  // Samples closer together than the latency spread still arrive in order.
  for (int i = 0; i < 1000; ++i) {
    Packet p = link.make(10.0 + i * 1e-5, 0.0, {});
    EXPECT_GT(p.t_ns, last);
    last = p.t_ns;
  }
}

TEST(SimLink, SequenceNumbersCountDeliveriesAndRestart) {
  SimLink link("x", Transport::hid, PacketKind::hid_input, 0, {}, 1);
  for (std::uint64_t i = 0; i < 5; ++i) {
    Packet p = link.make(0.01 * static_cast<double>(i), 0.0, {});
    link.deliver(p);
    EXPECT_EQ(p.seq, i);
  }
  link.restart();
  Packet p = link.make(1.0, 0.0, {});
  link.deliver(p);
  EXPECT_EQ(p.seq, 0U);
}

TEST(Corrupt, EveryKindAppearsAndChangesTheBytes) {
  Rng rng(9);
  std::array<int, kCorruptionCount> seen{};
  const std::vector<std::uint8_t> original(40, 0x5A);
  int unchanged = 0;
  for (int i = 0; i < 600; ++i) {
    std::vector<std::uint8_t> b = original;
    const Corruption k = corrupt(b, rng);
    ++seen[static_cast<std::size_t>(k)];
    if (k == Corruption::truncated) {
      EXPECT_LT(b.size(), original.size());
    } else {
      EXPECT_EQ(b.size(), original.size());
    }
    if (k == Corruption::bad_checksum) {
      EXPECT_NE(b.back(), original.back());
    }
    unchanged += b == original;
  }
  for (const int n : seen) EXPECT_GT(n, 150);
  // Only an even number of flips of one bit can undo itself: rare.
  EXPECT_LT(unchanged, 10);
  std::vector<std::uint8_t> empty;
  EXPECT_EQ(corrupt(empty, rng), Corruption::truncated);
  EXPECT_TRUE(empty.empty());
}

TEST(Corrupt, SameSeedSameDamage) {
  Rng a(3), b(3);
  for (int i = 0; i < 50; ++i) {
    std::vector<std::uint8_t> x(30, 1), y(30, 1);
    EXPECT_EQ(corrupt(x, a), corrupt(y, b));
    EXPECT_EQ(x, y);
  }
}

}  // namespace
}  // namespace demtrack::sim
