// DBC codec: golden bit layouts worked out by hand from the DBC rules
// (LSB0 numbering, Intel upward from the LSB, Motorola sawtooth from the
// MSB), property round trips, multiplexing, floats, and frame errors.
#include <gtest/gtest.h>

#include <bit>
#include <random>

#include "devices/dbc/dbc_codec.hpp"
#include "devices/dbc/dbc_parser.hpp"

namespace demtrack::dbc {
namespace {

using Bytes = std::vector<std::uint8_t>;

Signal sig(unsigned start, unsigned length, ByteOrder order, bool is_signed = false) {
  Signal s;
  s.name = "s";
  s.start_bit = start;
  s.length = length;
  s.order = order;
  s.is_signed = is_signed;
  return s;
}

TEST(DbcCodec, MotorolaGolden) {
  // 11|12@0: MSB at byte 1 bit 3, then byte 1 bits 2..0, then byte 2.
  const Bytes d = {0x00, 0x0A, 0xBC, 0, 0, 0, 0, 0};
  EXPECT_EQ(extract_raw(d, sig(11, 12, ByteOrder::big_endian)), 0xABCU);
  // 7|16@0-: int16 big-endian in bytes 0-1 (Xsens CAN layout).
  const Bytes e = {0xFF, 0xFE, 0x12, 0x34, 0, 0};
  EXPECT_EQ(to_physical(sig(7, 16, ByteOrder::big_endian, true),
                        extract_raw(e, sig(7, 16, ByteOrder::big_endian, true))),
            -2.0);
  // 23|16@0: bytes 2-3.
  EXPECT_EQ(extract_raw(e, sig(23, 16, ByteOrder::big_endian)), 0x1234U);
  // 5|10@0: byte 0 bits 5..0 then byte 1 bits 7..4.
  const Bytes f = {0x2A, 0x50};
  EXPECT_EQ(extract_raw(f, sig(5, 10, ByteOrder::big_endian)), 0x2A5U);  // 101010 0101
}

TEST(DbcCodec, IntelGolden) {
  // 4|12@1: low nibble of the value in byte 0 bits 7..4, then byte 1.
  const Bytes d = {0xC0, 0xAB};
  EXPECT_EQ(extract_raw(d, sig(4, 12, ByteOrder::little_endian)), 0xABCU);
  const Bytes e = {0xFF};
  EXPECT_EQ(to_physical(sig(0, 8, ByteOrder::little_endian, true), 0xFF), -1.0);
  EXPECT_EQ(to_physical(sig(0, 8, ByteOrder::little_endian, false),
                        extract_raw(e, sig(0, 8, ByteOrder::little_endian))),
            255.0);
}

TEST(DbcCodec, InsertTouchesOnlyTheSignalBits) {
  Bytes d(8, 0xFF);
  insert_raw(d, sig(11, 12, ByteOrder::big_endian), 0);
  EXPECT_EQ(d, (Bytes{0xFF, 0xF0, 0x00, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF}));
  Bytes e(2, 0);
  insert_raw(e, sig(4, 12, ByteOrder::little_endian), 0xABC);
  EXPECT_EQ(e, (Bytes{0xC0, 0xAB}));
}

TEST(DbcCodec, RandomLayoutsRoundTrip) {
  std::mt19937_64 rng(12345);
  for (int iter = 0; iter < 20000; ++iter) {
    const std::size_t size = (iter % 3 == 0) ? 64 : 8;  // classic and CAN FD frames
    const unsigned bits = static_cast<unsigned>(size * 8);
    const unsigned length = 1 + static_cast<unsigned>(rng() % 64);
    const auto order = (rng() & 1) ? ByteOrder::big_endian : ByteOrder::little_endian;
    unsigned start = 0;
    if (order == ByteOrder::little_endian) {
      start = static_cast<unsigned>(rng() % (bits - length + 1));
    } else {
      const unsigned msb0 = static_cast<unsigned>(rng() % (bits - length + 1));
      start = 8 * (msb0 / 8) + 7 - msb0 % 8;
    }
    const Signal s = sig(start, length, order);
    Bytes background(size);
    for (auto& b : background) b = static_cast<std::uint8_t>(rng());
    const std::uint64_t raw = rng() & (length == 64 ? ~0ULL : (1ULL << length) - 1);
    Bytes d = background;
    insert_raw(d, s, raw);
    ASSERT_EQ(extract_raw(d, s), raw) << start << "|" << length;
    // Clearing the signal again restores every other bit.
    insert_raw(d, s, 0);
    Bytes cleared = background;
    insert_raw(cleared, s, 0);
    ASSERT_EQ(d, cleared);
    // Exactly `length` bits belong to the signal.
    Bytes ones(size, 0);
    insert_raw(ones, s, ~0ULL);
    unsigned count = 0;
    for (const auto b : ones) count += static_cast<unsigned>(std::popcount(b));
    ASSERT_EQ(count, length);
  }
}

TEST(DbcCodec, PhysicalRawConversions) {
  Signal s = sig(0, 16, ByteOrder::little_endian, true);
  s.factor = 0.1;
  s.offset = -5;
  std::uint64_t raw = 0;
  EXPECT_EQ(to_raw(s, 10.0, raw), "");
  EXPECT_EQ(raw, 150U);
  EXPECT_EQ(to_raw(s, -10.0, raw), "");
  EXPECT_EQ(raw, 0xFFCEU);  // -50
  EXPECT_DOUBLE_EQ(to_physical(s, raw), -10.0);
  const std::string why = to_raw(s, 4000.0, raw);
  EXPECT_NE(why.find("outside the 16-bit signed range [-32768, 32767]"), std::string::npos) << why;
  EXPECT_NE(to_raw(s, std::nan(""), raw), "");
  Signal u64 = sig(0, 64, ByteOrder::little_endian, false);
  EXPECT_NE(to_raw(u64, 18446744073709551616.0, raw), "");  // 2^64
  EXPECT_NE(to_raw(u64, -1.0, raw), "");
  Signal i64 = sig(0, 64, ByteOrder::little_endian, true);
  EXPECT_NE(to_raw(i64, 9223372036854775808.0, raw), "");  // 2^63
  EXPECT_EQ(to_raw(i64, -9223372036854775808.0, raw), "");
  EXPECT_EQ(raw, 0x8000000000000000ULL);
  Signal f = sig(0, 32, ByteOrder::little_endian);
  f.value_type = ValueType::float32;
  EXPECT_EQ(to_raw(f, 1.5, raw), "");
  EXPECT_EQ(raw, std::bit_cast<std::uint32_t>(1.5f));
  EXPECT_EQ(to_physical(f, raw), 1.5);
}

constexpr std::string_view kDbc = R"(
BO_ 100 Engine: 8 Ecu
 SG_ Speed : 0|16@1+ (0.125,0) [0|8000] "rpm" Logger
 SG_ Temp : 23|8@0- (1,-40) [-40|215] "degC" Logger
 SG_ Mode M : 32|4@1+ (1,0) [0|15] "" Logger
 SG_ Load m1 : 40|8@1+ (0.5,0) [0|100] "%" Logger
 SG_ Torque m2 : 40|16@1- (0.1,0) [0|0] "Nm" Logger
BO_ 2147484672 Ext: 8 Ecu
 SG_ F : 0|32@1- (1,0) [0|0] "" Logger
 SG_ D : 39|32@0+ (1,0) [0|0] "" Logger
BO_ 400 ExtMux: 4 Ecu
 SG_ Outer M : 0|8@1+ (1,0) [0|0] "" Logger
 SG_ Inner m1M : 8|8@1+ (1,0) [0|0] "" Logger
 SG_ Leaf m3 : 16|16@1+ (1,0) [0|0] "" Logger
SIG_VALTYPE_ 2147484672 F : 1;
SG_MUL_VAL_ 400 Inner Outer 1-1;
SG_MUL_VAL_ 400 Leaf Inner 3-5, 7-7;
)";

class DbcCodecFrames : public ::testing::Test {
 protected:
  void SetUp() override {
    auto r = parse(kDbc);
    ASSERT_TRUE(r.database) << r.error->to_string();
    db_ = std::move(*r.database);
    codec_ = std::make_unique<Codec>(db_);
  }
  std::vector<std::string> names(const std::vector<SignalValue>& v) {
    std::vector<std::string> n;
    for (const auto& s : v) n.push_back(s.signal->name);
    return n;
  }
  Database db_;
  std::unique_ptr<Codec> codec_;
  DecodeErrors errors_;
  std::vector<SignalValue> out_;
};

TEST_F(DbcCodecFrames, SimpleMultiplexing) {
  // Speed 0x0640 * 0.125 = 200 rpm; Temp raw 0x3C = 60 -> 20 °C; Mode 1; Load 0x50 * 0.5 = 40 %.
  const Bytes d = {0x40, 0x06, 0x3C, 0x00, 0x01, 0x50, 0x00, 0x00};
  ASSERT_TRUE(codec_->decode(100, d, out_, errors_)) << errors_.last_message();
  EXPECT_EQ(names(out_), (std::vector<std::string>{"Speed", "Temp", "Mode", "Load"}));
  EXPECT_EQ(out_[0].value, 200.0);
  EXPECT_EQ(out_[1].value, 20.0);
  EXPECT_EQ(out_[3].value, 40.0);
  Bytes t = d;
  t[4] = 0x02;  // Mode 2 -> Torque
  t[5] = 0x9C;
  t[6] = 0xFF;  // -100 * 0.1 = -10 Nm
  ASSERT_TRUE(codec_->decode(100, t, out_, errors_));
  EXPECT_EQ(names(out_), (std::vector<std::string>{"Speed", "Temp", "Mode", "Torque"}));
  EXPECT_DOUBLE_EQ(out_[3].value, -10.0);
  t[4] = 0x03;  // no signal for mode 3
  ASSERT_TRUE(codec_->decode(100, t, out_, errors_));
  EXPECT_EQ(names(out_).size(), 3U);
}

TEST_F(DbcCodecFrames, ExtendedMultiplexing) {
  ASSERT_TRUE(codec_->decode(400, Bytes{1, 4, 0x34, 0x12}, out_, errors_));
  EXPECT_EQ(names(out_), (std::vector<std::string>{"Outer", "Inner", "Leaf"}));
  EXPECT_EQ(out_[2].value, 0x1234);
  ASSERT_TRUE(codec_->decode(400, Bytes{1, 7, 0, 0}, out_, errors_));
  EXPECT_EQ(names(out_).size(), 3U);
  ASSERT_TRUE(codec_->decode(400, Bytes{1, 6, 0, 0}, out_, errors_));
  EXPECT_EQ(names(out_), (std::vector<std::string>{"Outer", "Inner"}));
  ASSERT_TRUE(codec_->decode(400, Bytes{2, 4, 0, 0}, out_, errors_));  // Inner off -> Leaf off
  EXPECT_EQ(names(out_), (std::vector<std::string>{"Outer"}));
}

TEST_F(DbcCodecFrames, ExtendedIdAndFloat) {
  Bytes d(8, 0);
  const auto f = std::bit_cast<std::uint32_t>(-2.25f);
  for (int i = 0; i < 4; ++i)
    d[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(f >> (8 * i));
  d[4] = 0x01;  // D = 0x01000000 big-endian
  ASSERT_TRUE(codec_->decode(0x80000400U, d, out_, errors_)) << errors_.last_message();
  EXPECT_EQ(out_[0].value, -2.25);
  EXPECT_EQ(out_[1].value, 16777216.0);
  // The same id as a standard frame is unknown.
  EXPECT_FALSE(codec_->decode(0x400U, d, out_, errors_));
  EXPECT_EQ(errors_[DecodeError::unknown_id], 1U);
  // NaN float -> non_finite, no values.
  d[3] = 0x7F;
  d[2] = 0xC0;
  EXPECT_FALSE(codec_->decode(0x80000400U, d, out_, errors_));
  EXPECT_EQ(errors_[DecodeError::non_finite], 1U);
  EXPECT_TRUE(out_.empty());
}

TEST_F(DbcCodecFrames, WrongLengthAndRemoteFrames) {
  EXPECT_FALSE(codec_->decode(100, Bytes(7, 0), out_, errors_));
  EXPECT_FALSE(codec_->decode(100, Bytes(9, 0), out_, errors_));
  EXPECT_EQ(errors_[DecodeError::bad_length], 2U);
  EXPECT_NE(errors_.last_message().find("9 data bytes, DBC says 8"), std::string::npos);
  EXPECT_FALSE(codec_->decode(100 | 0x40000000U, Bytes{}, out_, errors_));
  EXPECT_EQ(errors_[DecodeError::unsupported], 1U);
}

TEST_F(DbcCodecFrames, EncodeRoundTripAndErrors) {
  const Message& m = *db_.find("Engine");
  const std::vector<NamedValue> v = {
      {"Speed", 200.0}, {"Temp", 20.0}, {"Mode", 2}, {"Torque", -10.0}};
  Bytes frame;
  ASSERT_EQ(codec_->encode(m, v, frame), "");
  EXPECT_EQ(frame, (Bytes{0x40, 0x06, 0x3C, 0x00, 0x02, 0x9C, 0xFF, 0x00}));
  ASSERT_TRUE(codec_->decode(100, frame, out_, errors_));
  EXPECT_DOUBLE_EQ(out_[3].value, -10.0);

  const std::vector<NamedValue> missing = {{"Speed", 1.0}, {"Temp", 0.0}, {"Mode", 1}};
  EXPECT_NE(codec_->encode(m, missing, frame).find("'Load' of 'Engine' not given"),
            std::string::npos);
  const std::vector<NamedValue> inactive = {
      {"Speed", 1.0}, {"Temp", 0.0}, {"Mode", 1}, {"Load", 1}, {"Torque", 1}};
  EXPECT_NE(codec_->encode(m, inactive, frame).find("'Torque' is not present"), std::string::npos);
  const std::vector<NamedValue> unknown = {{"Nope", 1.0}};
  EXPECT_NE(codec_->encode(m, unknown, frame).find("no signal 'Nope'"), std::string::npos);
  const std::vector<NamedValue> range = {{"Speed", -1.0}, {"Temp", 0.0}, {"Mode", 3}};
  EXPECT_NE(codec_->encode(m, range, frame).find("unsigned range"), std::string::npos);
}

}  // namespace
}  // namespace demtrack::dbc
