// MTData2: a golden message built by hand, fixed-point formats, round
// trips in every precision and frame, and every rejection path.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "devices/xbus/xbus_frame.hpp"
#include "devices/xbus/xbus_mtdata2.hpp"

namespace demtrack::xbus {
namespace {

using Bytes = std::vector<std::uint8_t>;

TEST(XbusMtData2, GoldenCounterAndIdentityQuaternion) {
  // PacketCounter 0x1234; Quaternion float32 ENU (1, 0, 0, 0).
  const Bytes data = {0x10, 0x20, 0x02, 0x12, 0x34,                          //
                      0x20, 0x10, 0x10, 0x3F, 0x80, 0x00, 0x00, 0x00, 0x00,  //
                      0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00};
  // By hand: FF+36+18 = 0x14D; counter item 0x78; quaternion item 0xFF;
  // total 0x2C4 -> checksum 0x100 - 0xC4 = 0x3C.
  const Bytes wire = encode(Message{0xFF, mid::kMtData2, data});
  ASSERT_EQ(wire.size(), 29U);
  EXPECT_EQ(wire[3], 0x18);
  EXPECT_EQ(wire.back(), 0x3C);

  ImuSample s;
  DecodeErrors errors;
  ASSERT_TRUE(decode_mtdata2(data, s, errors)) << errors.last_message();
  EXPECT_EQ(s.counter, 0x1234U);
  ASSERT_TRUE(s.orientation);
  EXPECT_EQ(s.orientation->w(), 1.0);
  EXPECT_EQ(s.orientation->vec().norm(), 0.0);
  EXPECT_EQ(s.frame, EarthFrame::enu);
  EXPECT_FALSE(s.gyro);
  EXPECT_EQ(errors.total(), 0U);
}

TEST(XbusMtData2, FixedPointGolden) {
  EXPECT_EQ(to_fp1220(1.0), 0x00100000);
  EXPECT_EQ(to_fp1220(-1.5), static_cast<std::int32_t>(0xFFE80000U));
  EXPECT_EQ(from_fp1220(static_cast<std::int32_t>(0xFFE80000U)), -1.5);
  EXPECT_FALSE(to_fp1220(2048.0));
  EXPECT_TRUE(to_fp1220(2047.5));
  EXPECT_FALSE(to_fp1220(std::numeric_limits<double>::quiet_NaN()));
  // fp16.32: 1.5 = integer 1, fraction 0x80000000; -1.5 = -2 + 0.5.
  EXPECT_EQ(to_fp1632(1.5), (std::int64_t{1} << 32) | 0x80000000LL);
  EXPECT_EQ(from_fp1632(-(std::int64_t{3} << 31)), -1.5);
  EXPECT_FALSE(to_fp1632(32768.0));

  // On the wire: fraction first, then integer part.
  ImuSample s;
  s.gyro = Eigen::Vector3d(1.5, -1.5, 0.0);
  OutputConfiguration c{{{DataType::rate_of_turn, Precision::fp1632, EarthFrame::enu, 100}}};
  Bytes payload;
  ASSERT_EQ(encode_mtdata2(s, c, payload), "");
  const Bytes expected = {0x80, 0x22, 18,                       //
                          0x80, 0x00, 0x00, 0x00, 0x00, 0x01,   // 1.5
                          0x80, 0x00, 0x00, 0x00, 0xFF, 0xFE,   // -1.5
                          0x00, 0x00, 0x00, 0x00, 0x00, 0x00};  // 0
  EXPECT_EQ(payload, expected);
}

TEST(XbusMtData2, DataIdBits) {
  EXPECT_EQ((OutputItem{DataType::quaternion, Precision::float64, EarthFrame::ned, 0}.data_id()),
            0x2017);
  EXPECT_EQ(
      (OutputItem{DataType::free_acceleration, Precision::fp1220, EarthFrame::nwu, 0}.data_id()),
      0x4039);
  // Sensor-frame data carries no frame bits; integer data no format bits.
  EXPECT_EQ((OutputItem{DataType::rate_of_turn, Precision::fp1632, EarthFrame::ned, 0}.data_id()),
            0x8022);
  EXPECT_EQ(
      (OutputItem{DataType::packet_counter, Precision::float64, EarthFrame::nwu, 0}.data_id()),
      0x1020);
}

ImuSample full_sample() {
  ImuSample s;
  s.counter = 4321;
  s.device_ns = 123'456'700'000;  // multiple of 100 µs
  s.gyro = Eigen::Vector3d(0.25, -1.125, 3.0);
  s.accel = Eigen::Vector3d(0.1, -0.2, 9.81);
  s.free_accel = Eigen::Vector3d(-0.5, 0.75, 0.125);
  s.mag = Eigen::Vector3d(0.3, -0.4, 0.5);
  s.mag_unit = MagUnit::normalized;
  s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  s.delta_q = Eigen::Quaterniond(Eigen::AngleAxisd(0.01, Eigen::Vector3d(0, 1, 0)));
  s.delta_v = Eigen::Vector3d(0.01, 0.02, -0.03);
  s.status.raw = (1U << 1) | (1U << 9) | (1U << 15);
  s.frame = EarthFrame::enu;
  return s;
}

double tolerance(Precision p) {
  switch (p) {
    case Precision::float32: return 2e-6 * 10;  // values up to ~10
    case Precision::fp1220: return 1.0 / (1 << 20);
    case Precision::fp1632: return 1e-9;
    case Precision::float64: return 1e-12;
  }
  return 0;
}

class RoundTrip : public ::testing::TestWithParam<std::tuple<Precision, EarthFrame>> {};

TEST_P(RoundTrip, EveryFieldSurvives) {
  const auto [prec, frame] = GetParam();
  ImuSample in = full_sample();
  in.frame = frame;
  OutputConfiguration c;
  for (const auto t : {DataType::packet_counter, DataType::sample_time_fine, DataType::quaternion,
                       DataType::delta_v, DataType::acceleration, DataType::free_acceleration,
                       DataType::rate_of_turn, DataType::delta_q, DataType::magnetic_field,
                       DataType::status_word}) {
    c.items.push_back(OutputItem{t, prec, frame, 100});
  }
  Bytes payload;
  ASSERT_EQ(encode_mtdata2(in, c, payload), "");
  ImuSample out;
  DecodeErrors errors;
  ASSERT_TRUE(decode_mtdata2(payload, out, errors)) << errors.last_message();
  EXPECT_EQ(errors.total(), 0U);
  const double tol = tolerance(prec);
  EXPECT_EQ(out.counter, in.counter);
  EXPECT_EQ(out.device_ns, in.device_ns);
  EXPECT_EQ(out.frame, frame);
  EXPECT_LT((*out.gyro - *in.gyro).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((*out.accel - *in.accel).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((*out.free_accel - *in.free_accel).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((*out.mag - *in.mag).cwiseAbs().maxCoeff(), tol);
  EXPECT_EQ(out.mag_unit, MagUnit::normalized);
  EXPECT_LT((*out.delta_v - *in.delta_v).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT(out.orientation->angularDistance(*in.orientation), 4 * tol);
  EXPECT_LT(out.delta_q->angularDistance(*in.delta_q), 4 * tol);
  EXPECT_EQ(out.status.raw, in.status.raw);
  EXPECT_TRUE(out.status.orientation_valid);
  EXPECT_TRUE(out.status.clipping_acc);
  EXPECT_FALSE(out.status.clipping_gyro);
  EXPECT_TRUE(out.status.clipping_mag);
}

TEST_P(RoundTrip, RotationMatrixAndEulerGiveTheQuaternion) {
  const auto [prec, frame] = GetParam();
  ImuSample in = full_sample();
  in.frame = frame;
  for (const auto t : {DataType::rotation_matrix, DataType::euler}) {
    OutputConfiguration c{{{t, prec, frame, 100}}};
    Bytes payload;
    ASSERT_EQ(encode_mtdata2(in, c, payload), "");
    ImuSample out;
    DecodeErrors errors;
    ASSERT_TRUE(decode_mtdata2(payload, out, errors)) << errors.last_message();
    ASSERT_TRUE(out.orientation);
    // Euler angles are in degrees: their quantum is 180/π times larger.
    const double tol = (t == DataType::euler ? 60 : 4) * tolerance(prec) + 1e-12;
    EXPECT_LT(out.orientation->angularDistance(*in.orientation), tol) << to_string(t);
  }
}

INSTANTIATE_TEST_SUITE_P(
    AllPrecisionsAndFrames, RoundTrip,
    ::testing::Combine(::testing::Values(Precision::float32, Precision::fp1220, Precision::fp1632,
                                         Precision::float64),
                       ::testing::Values(EarthFrame::enu, EarthFrame::ned, EarthFrame::nwu)));

TEST(XbusMtData2, EncoderConvertsEarthFrame) {
  // A sensor aligned with ENU, reported in NED: x_ned = y_enu, y_ned = x_enu, z_ned = -z_enu.
  ImuSample in;
  in.frame = EarthFrame::enu;
  in.orientation = Eigen::Quaterniond::Identity();
  in.free_accel = Eigen::Vector3d(1, 2, 3);
  OutputConfiguration c{{{DataType::quaternion, Precision::float64, EarthFrame::ned, 0},
                         {DataType::free_acceleration, Precision::float64, EarthFrame::ned, 0}}};
  Bytes payload;
  ASSERT_EQ(encode_mtdata2(in, c, payload), "");
  ImuSample out;
  DecodeErrors errors;
  ASSERT_TRUE(decode_mtdata2(payload, out, errors));
  EXPECT_EQ(out.frame, EarthFrame::ned);
  EXPECT_LT((*out.free_accel - Eigen::Vector3d(2, 1, -3)).norm(), 1e-12);
  const Eigen::Vector3d x_earth = *out.orientation * Eigen::Vector3d::UnitX();
  EXPECT_LT((x_earth - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);  // sensor x points east
}

TEST(XbusMtData2, EulerConventionIsZyx) {
  // Roll 90°: sensor y maps to earth z.
  const Bytes data = {0x20, 0x33, 24,                   // Euler float64 ENU
                      0x40, 0x56, 0x80, 0, 0, 0, 0, 0,  // 90.0
                      0,    0,    0,    0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  ImuSample s;
  DecodeErrors errors;
  ASSERT_TRUE(decode_mtdata2(data, s, errors)) << errors.last_message();
  const Eigen::Vector3d y = *s.orientation * Eigen::Vector3d::UnitY();
  EXPECT_LT((y - Eigen::Vector3d::UnitZ()).norm(), 1e-12);
}

TEST(XbusMtData2, SampleTimeFineAndCoarse) {
  const Bytes fine_only = {0x10, 0x60, 4, 0x00, 0x01, 0x86, 0xA0};  // 100000 ticks = 10 s
  ImuSample s;
  DecodeErrors errors;
  ASSERT_TRUE(decode_mtdata2(fine_only, s, errors));
  EXPECT_EQ(s.device_ns, 10'000'000'000);
  // Coarse 7 s plus fine 100003 ticks: sub-second part 3 ticks = 300 µs.
  const Bytes both = {0x10, 0x60, 4, 0x00, 0x01, 0x86, 0xA3, 0x10, 0x70, 4, 0, 0, 0, 7};
  ASSERT_TRUE(decode_mtdata2(both, s, errors));
  EXPECT_EQ(s.device_ns, 7'000'300'000);
}

TEST(XbusMtData2, UnknownIdSkippedAndCounted) {
  const Bytes data = {0x50, 0x42, 3, 0xAA, 0xBB, 0xCC,  // unknown type 0x5040
                      0x10, 0x20, 2, 0x00, 0x07};
  ImuSample s;
  DecodeErrors errors;
  ASSERT_TRUE(decode_mtdata2(data, s, errors));
  EXPECT_EQ(s.counter, 7U);
  EXPECT_EQ(errors[DecodeError::unknown_id], 1U);
  EXPECT_NE(errors.last_message().find("0x5042"), std::string::npos);
}

TEST(XbusMtData2, StatusByteIsTheStatusWordsLowByte) {
  // MT Manager offers StatusByte (0xE010, 1 byte) or StatusWord (0xE020,
  // 4 bytes); the byte is the word's bits 0..7. Before: unknown_id, no status.
  const Bytes with_byte = {0x10, 0x20, 2, 0x00, 0x07,  // PacketCounter 7
                           0xE0, 0x10, 1, 0x03};  // StatusByte: self-test OK, orientation valid
  ImuSample s;
  DecodeErrors errors;
  ASSERT_TRUE(decode_mtdata2(with_byte, s, errors)) << errors.last_message();
  EXPECT_EQ(errors.total(), 0U) << errors.last_message();
  EXPECT_EQ(s.status.raw, 0x03U);
  EXPECT_TRUE(s.status.orientation_valid);
  EXPECT_FALSE(s.status.clipping_acc);
  // Encoded back to the same bytes under a configuration asking for it.
  const OutputConfiguration config{
      {{DataType::packet_counter, Precision::float32, EarthFrame::enu, 0xFFFF},
       {DataType::status_byte, Precision::float32, EarthFrame::enu, 0xFFFF}}};
  Bytes again;
  ASSERT_EQ(encode_mtdata2(s, config, again), "");
  EXPECT_EQ(again, with_byte);
  // A StatusByte of four bytes is a length error.
  const Bytes wrong = {0xE0, 0x10, 4, 0x00, 0x00, 0x00, 0x03};
  EXPECT_FALSE(decode_mtdata2(wrong, s, errors));
  EXPECT_EQ(errors[DecodeError::bad_length], 1U);
  // With both, the whole word wins, whatever the order.
  const Bytes both = {0xE0, 0x20, 4, 0x00, 0x00, 0x01, 0x03,  // word: + clipping acc X
                      0xE0, 0x10, 1, 0x01};
  ImuSample t;
  ASSERT_TRUE(decode_mtdata2(both, t, errors));
  EXPECT_EQ(t.status.raw, 0x103U);
  EXPECT_TRUE(t.status.clipping_acc);
  EXPECT_EQ(data_type_from_string("status_byte"), DataType::status_byte);
}

TEST(XbusMtData2, NanGivesNonFiniteAndNoSample) {
  ImuSample s;
  s.counter = 99;
  const Bytes data = {0x80, 0x20, 12, 0x7F, 0xC0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0};
  DecodeErrors errors;
  EXPECT_FALSE(decode_mtdata2(data, s, errors));
  EXPECT_EQ(errors[DecodeError::non_finite], 1U);
  EXPECT_EQ(s.counter, 99U);  // untouched
  // Infinity in float64 too.
  const Bytes inf = {0x40, 0x23, 24, 0x7F, 0xF0, 0, 0, 0, 0, 0, 0, 0, 0, 0,
                     0,    0,    0,  0,    0,    0, 0, 0, 0, 0, 0, 0, 0};
  EXPECT_FALSE(decode_mtdata2(inf, s, errors));
  EXPECT_EQ(errors[DecodeError::non_finite], 2U);
}

TEST(XbusMtData2, WrongSizesAndTruncation) {
  DecodeErrors errors;
  ImuSample s;
  // Rate of turn float32 must be 12 bytes, not 8.
  EXPECT_FALSE(decode_mtdata2(Bytes{0x80, 0x20, 8, 0, 0, 0, 0, 0, 0, 0, 0}, s, errors));
  EXPECT_EQ(errors[DecodeError::bad_length], 1U);
  // fp16.32 quaternion must be 24 bytes, 16 given.
  Bytes q = {0x20, 0x12, 16};
  q.resize(19, 0);
  EXPECT_FALSE(decode_mtdata2(q, s, errors));
  EXPECT_EQ(errors[DecodeError::bad_length], 2U);
  // Item declares more bytes than remain.
  EXPECT_FALSE(decode_mtdata2(Bytes{0x10, 0x20, 2, 0x00}, s, errors));
  EXPECT_EQ(errors[DecodeError::bad_length], 3U);
  // Dangling header.
  EXPECT_FALSE(decode_mtdata2(Bytes{0x10, 0x20, 2, 0, 1, 0x10}, s, errors));
  EXPECT_EQ(errors[DecodeError::too_short], 1U);
  // PacketCounter with 4 bytes.
  EXPECT_FALSE(decode_mtdata2(Bytes{0x10, 0x20, 4, 0, 0, 0, 1}, s, errors));
  EXPECT_EQ(errors[DecodeError::bad_length], 4U);
}

TEST(XbusMtData2, InvalidOrConflictingFrames) {
  DecodeErrors errors;
  ImuSample s;
  Bytes q = {0x20, 0x1C, 16, 0x3F, 0x80};  // frame bits 0xC
  q.resize(19, 0);
  EXPECT_FALSE(decode_mtdata2(q, s, errors));
  EXPECT_EQ(errors[DecodeError::unsupported], 1U);
  Bytes mixed = {0x20, 0x14, 16, 0x3F, 0x80};  // quaternion NED
  mixed.resize(19, 0);
  mixed.insert(mixed.end(), {0x40, 0x30, 12});  // free acc ENU
  mixed.resize(mixed.size() + 12, 0);
  EXPECT_FALSE(decode_mtdata2(mixed, s, errors));
  EXPECT_EQ(errors[DecodeError::unsupported], 2U);
}

TEST(XbusMtData2, NonUnitQuaternionRejected) {
  Bytes q = {0x20, 0x10, 16, 0x3F, 0x00};  // w = 0.5
  q.resize(19, 0);
  DecodeErrors errors;
  ImuSample s;
  EXPECT_FALSE(decode_mtdata2(q, s, errors));
  EXPECT_EQ(errors[DecodeError::out_of_range], 1U);
}

TEST(XbusMtData2, EncodeRejectsUnrepresentable) {
  ImuSample s;
  s.accel = Eigen::Vector3d(3000.0, 0, 0);  // beyond fp12.20
  OutputConfiguration c{{{DataType::acceleration, Precision::fp1220, EarthFrame::enu, 0}}};
  Bytes out = {0xEE};
  EXPECT_NE(encode_mtdata2(s, c, out), "");
  EXPECT_EQ(out, Bytes{0xEE});  // unchanged
  s.accel = Eigen::Vector3d(std::nan(""), 0, 0);
  c.items[0].precision = Precision::float64;
  EXPECT_NE(encode_mtdata2(s, c, out), "");
  EXPECT_EQ(out, Bytes{0xEE});
}

TEST(XbusMtData2, OutputConfigurationRoundTripAndErrors) {
  OutputConfiguration c{{{DataType::packet_counter, Precision::float32, EarthFrame::enu, 0xFFFF},
                         {DataType::quaternion, Precision::fp1632, EarthFrame::nwu, 400},
                         {DataType::rate_of_turn, Precision::float64, EarthFrame::enu, 400}}};
  const Bytes wire = encode_output_configuration(c);
  EXPECT_EQ(wire, (Bytes{0x10, 0x20, 0xFF, 0xFF, 0x20, 0x1A, 0x01, 0x90, 0x80, 0x23, 0x01, 0x90}));
  std::string why;
  EXPECT_EQ(decode_output_configuration(wire, why), c);
  EXPECT_FALSE(decode_output_configuration(Bytes{0x10, 0x20, 0}, why));
  EXPECT_NE(why.find("multiple of 4"), std::string::npos);
  EXPECT_FALSE(decode_output_configuration(Bytes{0x77, 0x70, 0, 0}, why));
  EXPECT_NE(why.find("unknown data id 0x7770"), std::string::npos);
  EXPECT_FALSE(
      decode_output_configuration(Bytes{0x10, 0x23, 0, 0}, why));  // format bits on an integer
  EXPECT_FALSE(decode_output_configuration(Bytes(std::size_t{33} * 4, 0), why));
  EXPECT_NE(why.find("at most 32"), std::string::npos);
}

}  // namespace
}  // namespace demtrack::xbus
