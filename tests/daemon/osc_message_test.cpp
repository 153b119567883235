// OSC 1.0 encoding against the specification's own byte examples and the
// bundle layout byte by byte, the bundle also read back by liblo (what a
// third-party reader makes of every argument type is in
// osc_liblo_conformance_test).
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <vector>

#include "daemon/outputs/vmc/osc_message.hpp"
#include "tests/daemon/liblo_osc_reader.hpp"

namespace demtrack::daemon::osc {
namespace {

using Bytes = std::vector<std::uint8_t>;

TEST(OscMessage, MatchesTheSpecificationsFrequencyExample) {
  Bytes out;
  const std::array<Arg, 1> args = {440.0f};
  append_message(out, "/oscillator/4/frequency", args);
  const Bytes expected = {0x2f, 0x6f, 0x73, 0x63, 0x69, 0x6c, 0x6c, 0x61, 0x74, 0x6f, 0x72,
                          0x2f, 0x34, 0x2f, 0x66, 0x72, 0x65, 0x71, 0x75, 0x65, 0x6e, 0x63,
                          0x79, 0x00, 0x2c, 0x66, 0x00, 0x00, 0x43, 0xdc, 0x00, 0x00};
  EXPECT_EQ(out, expected);
  EXPECT_EQ(message_size("/oscillator/4/frequency", args), expected.size());
}

TEST(OscMessage, MatchesTheSpecificationsMixedArgumentExample) {
  Bytes out;
  const std::array<Arg, 5> args = {std::int32_t{1000}, std::int32_t{-1}, Str{"hello"}, 1.234f,
                                   5.678f};
  append_message(out, "/foo", args);
  const Bytes expected = {0x2f, 0x66, 0x6f, 0x6f, 0x00, 0x00, 0x00, 0x00, 0x2c, 0x69,
                          0x69, 0x73, 0x66, 0x66, 0x00, 0x00, 0x00, 0x00, 0x03, 0xe8,
                          0xff, 0xff, 0xff, 0xff, 0x68, 0x65, 0x6c, 0x6c, 0x6f, 0x00,
                          0x00, 0x00, 0x3f, 0x9d, 0xf3, 0xb6, 0x40, 0xb5, 0xb2, 0x2d};
  EXPECT_EQ(out, expected);
  EXPECT_EQ(message_size("/foo", args), expected.size());
}

TEST(OscMessage, PadsStringsOfEveryLengthToFourWithAtLeastOneNul) {
  for (std::size_t n = 0; n < 9; ++n) {
    const std::string s(n, 'a');
    Bytes out;
    const std::array<Arg, 1> args = {Str{s}};
    append_message(out, "/s", args);
    // "/s\0\0" + ",s\0\0" + string
    ASSERT_EQ(out.size(), 8 + padded_string_size(n)) << n;
    EXPECT_EQ(out.size() % 4, 0u);
    EXPECT_EQ(out[8 + n], 0) << n;
  }
}

TEST(OscBundle, HasHeaderTimeTagAndSizePrefixedElements) {
  Bytes out;
  BundleWriter w(out);
  w.begin(0x0102030405060708ull);
  const std::array<Arg, 1> a = {std::int32_t{7}};
  w.add("/a", a);
  w.add("/bb", {});
  ASSERT_EQ(out.size(), 16 + (4 + 12) + (4 + 8));
  EXPECT_EQ(std::string(out.begin(), out.begin() + 8), std::string("#bundle\0", 8));
  EXPECT_EQ(out[8], 0x01);
  EXPECT_EQ(out[15], 0x08);
  EXPECT_EQ(out[19], 12);  // big-endian size of "/a\0\0,i\0\0" + int
  EXPECT_EQ(w.elements(), 2u);
  EXPECT_EQ(w.size(), out.size());

  const auto r = test::liblo_read(out);
  ASSERT_TRUE(r.packet) << r.error;
  EXPECT_TRUE(r.packet->is_bundle);
  EXPECT_EQ(r.packet->time_tag, 0x0102030405060708ull);
  ASSERT_EQ(r.packet->messages.size(), 2u);
  EXPECT_EQ(r.packet->messages[0].address, "/a");
  EXPECT_EQ(std::get<std::int32_t>(r.packet->messages[0].args.at(0)), 7);
  EXPECT_EQ(r.packet->messages[1].address, "/bb");
  EXPECT_TRUE(r.packet->messages[1].args.empty());
}

}  // namespace
}  // namespace demtrack::daemon::osc
