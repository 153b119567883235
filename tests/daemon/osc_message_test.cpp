// OSC 1.0 encoding against the specification's own byte examples, bundle
// layout, and the decoder's round trip and its errors on malformed bytes.
#include <gtest/gtest.h>

#include <array>
#include <cstdint>
#include <vector>

#include "daemon/outputs/vmc/osc_decoder.hpp"
#include "daemon/outputs/vmc/osc_message.hpp"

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

  const DecodeResult r = decode_packet(out);
  ASSERT_TRUE(r.packet) << r.error;
  EXPECT_TRUE(r.packet->is_bundle);
  EXPECT_EQ(r.packet->time_tag, 0x0102030405060708ull);
  ASSERT_EQ(r.packet->messages.size(), 2u);
  EXPECT_EQ(r.packet->messages[0].address, "/a");
  EXPECT_EQ(std::get<std::int32_t>(r.packet->messages[0].args.at(0)), 7);
  EXPECT_EQ(r.packet->messages[1].address, "/bb");
  EXPECT_TRUE(r.packet->messages[1].args.empty());
}

TEST(OscDecoder, RoundTripsEveryArgumentType) {
  const std::array<std::uint8_t, 5> blob = {1, 2, 3, 4, 5};
  const std::array<Arg, 8> args = {
      std::int32_t{-42}, 3.5f, Str{"text"}, Blob{blob}, std::int64_t{-1234567890123}, 2.25,
      TimeTag{99},       true};
  Bytes out;
  append_message(out, "/all", args);
  out.resize(out.size());
  const DecodeResult r = decode_packet(out);
  ASSERT_TRUE(r.packet) << r.error;
  ASSERT_EQ(r.packet->messages.size(), 1u);
  const DecodedMessage& m = r.packet->messages[0];
  EXPECT_EQ(m.type_tags, "ifsbhdtT");
  EXPECT_EQ(std::get<std::int32_t>(m.args[0]), -42);
  EXPECT_EQ(std::get<float>(m.args[1]), 3.5f);
  EXPECT_EQ(std::get<std::string>(m.args[2]), "text");
  EXPECT_EQ(std::get<std::vector<std::uint8_t>>(m.args[3]),
            std::vector<std::uint8_t>(blob.begin(), blob.end()));
  EXPECT_EQ(std::get<std::int64_t>(m.args[4]), -1234567890123);
  EXPECT_EQ(std::get<double>(m.args[5]), 2.25);
  EXPECT_EQ(std::get<DecodedTimeTag>(m.args[6]).value, 99u);
  EXPECT_EQ(std::get<bool>(m.args[7]), true);
}

Bytes sample_message() {
  Bytes out;
  const std::array<Arg, 2> args = {Str{"name"}, 1.0f};
  append_message(out, "/x/y", args);
  return out;
}

TEST(OscDecoder, RejectsEveryTruncation) {
  const Bytes full = sample_message();
  for (std::size_t n = 0; n < full.size(); ++n) {
    const Bytes cut(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(n));
    const DecodeResult r = decode_packet(cut);
    // A cut right after the address is an (old-style) argument-less message.
    if (n == 8) {
      ASSERT_TRUE(r.packet) << r.error;
      EXPECT_TRUE(r.packet->messages[0].args.empty());
      continue;
    }
    EXPECT_FALSE(r.packet) << "length " << n;
    EXPECT_FALSE(r.error.empty());
  }
}

TEST(OscDecoder, NamesWhatIsWrong) {
  Bytes b = sample_message();
  b[6] = 'z';  // padding after "/x/y\0"
  EXPECT_NE(decode_packet(b).error.find("non-zero string padding at byte 0"), std::string::npos)
      << decode_packet(b).error;

  b = sample_message();
  b[9] = 'q';  // type tag
  EXPECT_NE(decode_packet(b).error.find("unsupported type tag 'q'"), std::string::npos);

  b = sample_message();
  b[0] = 'x';
  EXPECT_NE(decode_packet(b).error.find("does not start with '/'"), std::string::npos);

  b = sample_message();
  b.push_back(0);
  b.push_back(0);
  b.push_back(0);
  b.push_back(0);
  EXPECT_NE(decode_packet(b).error.find("bytes left after the last argument"), std::string::npos);

  Bytes bundle;
  BundleWriter w(bundle);
  w.begin();
  w.add("/a", {});
  bundle[19] = 200;  // element size past the end
  EXPECT_NE(decode_packet(bundle).error.find("element runs past the end at byte 20"),
            std::string::npos)
      << decode_packet(bundle).error;
  bundle[19] = 6;  // not a multiple of 4
  EXPECT_NE(decode_packet(bundle).error.find("not a multiple of 4"), std::string::npos);

  EXPECT_EQ(decode_packet(Bytes{}).error, "empty packet");
}

TEST(OscDecoder, LimitsBundleNesting) {
  // A bundle holding a bundle holding a message.
  Bytes inner;
  BundleWriter wi(inner);
  wi.begin();
  wi.add("/deep", {});
  Bytes outer;
  BundleWriter wo(outer);
  wo.begin();
  const std::size_t at = outer.size();
  outer.resize(at + 4);
  outer[at + 3] = static_cast<std::uint8_t>(inner.size());
  outer.insert(outer.end(), inner.begin(), inner.end());
  ASSERT_TRUE(decode_packet(outer, 2).packet);
  EXPECT_EQ(decode_packet(outer, 2).packet->messages.at(0).address, "/deep");
  EXPECT_NE(decode_packet(outer, 1).error.find("nested too deep"), std::string::npos);
}

}  // namespace
}  // namespace demtrack::daemon::osc
