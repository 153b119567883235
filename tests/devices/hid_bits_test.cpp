#include "devices/hid/hid_bits.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <random>
#include <vector>

namespace demtrack::hid {
namespace {

// 0xB5 0x6C 0xF0 0x0F is the little-endian word 0x0FF06CB5.
constexpr std::array<std::uint8_t, 4> kBytes = {0xB5, 0x6C, 0xF0, 0x0F};

TEST(HidBits, ExtractsAtOddOffsetsAndSizes) {
  std::uint64_t v = 0;
  ASSERT_TRUE(extract_bits(kBytes, 3, 7, v));
  EXPECT_EQ(v, 22U);  // bits 3..9 = 0b0010110
  ASSERT_TRUE(extract_bits(kBytes, 13, 12, v));
  EXPECT_EQ(v, 0xF83U);
  ASSERT_TRUE(extract_bits(kBytes, 1, 29, v));
  EXPECT_EQ(v, 0x7F8365AU);
  ASSERT_TRUE(extract_bits(kBytes, 0, 1, v));
  EXPECT_EQ(v, 1U);
  ASSERT_TRUE(extract_bits(kBytes, 31, 1, v));
  EXPECT_EQ(v, 0U);
  ASSERT_TRUE(extract_bits(kBytes, 0, 32, v));
  EXPECT_EQ(v, 0x0FF06CB5U);
}

TEST(HidBits, SignExtendsTwosComplement) {
  EXPECT_EQ(sign_extend(0xF83, 12), -125);
  EXPECT_EQ(sign_extend(0x7FF, 12), 2047);
  EXPECT_EQ(sign_extend(0x800, 12), -2048);
  EXPECT_EQ(sign_extend(0x1, 1), -1);
  EXPECT_EQ(sign_extend(0x0, 1), 0);
  EXPECT_EQ(sign_extend(0xFFFF, 16), -1);
  EXPECT_EQ(sign_extend(0x8000000000000000ULL, 64), INT64_MIN);
  // Bits above the field are ignored.
  EXPECT_EQ(sign_extend(0xFF05, 4), 5);
}

TEST(HidBits, RejectsFieldsPastTheEnd) {
  std::uint64_t v = 1234;
  EXPECT_FALSE(extract_bits(kBytes, 25, 8, v));
  EXPECT_FALSE(extract_bits(kBytes, 33, 0, v));
  EXPECT_FALSE(extract_bits(kBytes, 0, 65, v));
  EXPECT_FALSE(extract_bits({}, 0, 1, v));
  EXPECT_FALSE(extract_bits(kBytes, UINT64_MAX - 2, 8, v));
  EXPECT_EQ(v, 1234U);
  std::array<std::uint8_t, 2> out{};
  EXPECT_FALSE(insert_bits(out, 9, 8, 0xFF));
  EXPECT_EQ(out[0], 0);
  EXPECT_EQ(out[1], 0);
  EXPECT_TRUE(extract_bits(kBytes, 32, 0, v));
}

TEST(HidBits, InsertLeavesNeighboursUntouched) {
  std::array<std::uint8_t, 3> out = {0xFF, 0xFF, 0xFF};
  ASSERT_TRUE(insert_bits(out, 5, 9, 0));
  // Bits 5..13 cleared: byte0 keeps bits 0..4 (0x1F), byte1 keeps bits 14..15 (0xC0).
  EXPECT_EQ(out[0], 0x1F);
  EXPECT_EQ(out[1], 0xC0);
  EXPECT_EQ(out[2], 0xFF);
  ASSERT_TRUE(insert_bits(out, 5, 9, 0x1FF));
  EXPECT_EQ(out[0], 0xFF);
  EXPECT_EQ(out[1], 0xFF);
  // Only the low bit_count bits of the value are written.
  std::array<std::uint8_t, 1> one{};
  ASSERT_TRUE(insert_bits(one, 2, 3, 0xFFFF));
  EXPECT_EQ(one[0], 0x1C);
}

// Reference model: the report as one little-endian big integer, one bit at a time.
std::uint64_t reference_extract(const std::vector<std::uint8_t>& d, std::uint64_t off, unsigned n) {
  std::uint64_t v = 0;
  for (unsigned i = 0; i < n; ++i) {
    const std::uint64_t b = off + i;
    v |= static_cast<std::uint64_t>((d[b / 8] >> (b % 8)) & 1U) << i;
  }
  return v;
}

TEST(HidBits, RandomFieldsMatchBitByBitReferenceAndRoundTrip) {
  std::mt19937_64 rng(42);
  for (int trial = 0; trial < 2000; ++trial) {
    std::vector<std::uint8_t> d(1 + rng() % 12);
    for (auto& b : d) b = static_cast<std::uint8_t>(rng());
    const unsigned total = static_cast<unsigned>(d.size() * 8);
    const unsigned n = static_cast<unsigned>(rng() % (std::min(total, 64U) + 1));
    const std::uint64_t off = rng() % (total - n + 1);
    std::uint64_t got = 0;
    ASSERT_TRUE(extract_bits(d, off, n, got));
    ASSERT_EQ(got, reference_extract(d, off, n)) << "off " << off << " n " << n;
    const std::uint64_t value = rng() & (n == 64 ? ~0ULL : ((1ULL << n) - 1));
    auto before = d;
    ASSERT_TRUE(insert_bits(d, off, n, value));
    ASSERT_TRUE(extract_bits(d, off, n, got));
    ASSERT_EQ(got, value);
    for (unsigned b = 0; b < total; ++b) {
      if (b >= off && b < off + n) continue;
      ASSERT_EQ((d[b / 8] >> (b % 8)) & 1U, (before[b / 8] >> (b % 8)) & 1U)
          << "bit " << b << " changed";
    }
  }
}

}  // namespace
}  // namespace demtrack::hid
