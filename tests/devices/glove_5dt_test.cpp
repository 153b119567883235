#include "devices/glove_5dt/glove_5dt.hpp"

#include <gtest/gtest.h>

#include <vector>

#include "hid_test_support.hpp"

namespace demtrack {
namespace {

using Bytes = std::vector<std::uint8_t>;
using testing::CollectingSink;
using testing::hid_packet;

TEST(Glove5dt, PidTable) {
  struct Row {
    std::uint16_t pid;
    Hand hand;
    std::uint8_t sensors;
    Glove5dtLink link;
  };
  const Row rows[] = {
      {0x0000, Hand::right, 14, Glove5dtLink::wired},
      {0x0001, Hand::left, 14, Glove5dtLink::wired},
      {0x0002, Hand::right, 14, Glove5dtLink::wireless_a},
      {0x0003, Hand::left, 14, Glove5dtLink::wireless_a},
      {0x0006, Hand::right, 14, Glove5dtLink::wireless_b},
      {0x0007, Hand::left, 14, Glove5dtLink::wireless_b},
      {0x0010, Hand::right, 5, Glove5dtLink::wired},
      {0x0011, Hand::left, 5, Glove5dtLink::wired},
      {0x0012, Hand::right, 5, Glove5dtLink::wireless_a},
      {0x0013, Hand::left, 5, Glove5dtLink::wireless_a},
      {0x0016, Hand::right, 5, Glove5dtLink::wireless_b},
      {0x0017, Hand::left, 5, Glove5dtLink::wireless_b},
  };
  for (const Row& r : rows) {
    const auto m = glove_5dt_model(r.pid);
    ASSERT_TRUE(m.has_value()) << r.pid;
    EXPECT_EQ(m->hand, r.hand) << r.pid;
    EXPECT_EQ(m->sensors, r.sensors) << r.pid;
    EXPECT_EQ(m->link, r.link) << r.pid;  // port B is not mistaken for port A
    EXPECT_EQ(glove_5dt_pid(*m), r.pid);
  }
  for (std::uint16_t bad : {0x0004, 0x0005, 0x0008, 0x0014, 0x0020, 0x0100, 0x8000}) {
    EXPECT_FALSE(glove_5dt_model(bad).has_value()) << bad;
  }
}

// Hand-built 14-sensor report: slot i holds 0x0100 * i + 0x23 big-endian,
// slot 1 the full-scale 0x0FFF; slots 14, 15 and bytes 32..63 are junk the
// decoder must ignore.
Bytes golden14() {
  Bytes b(64, 0xEE);
  for (int i = 0; i < 16; ++i) {
    b[2 * i] = static_cast<std::uint8_t>(i);
    b[2 * i + 1] = 0x23;
  }
  b[2] = 0x0F;
  b[3] = 0xFF;
  return b;
}

TEST(Glove5dt, Golden14SensorReport) {
  Glove5dtDecoder dec(*glove_5dt_model(0x0001));
  EXPECT_EQ(dec.name(), "5dt-ultra");
  CollectingSink sink;
  dec.decode(hid_packet(golden14(), PacketKind::hid_input, 42), sink);
  ASSERT_EQ(dec.errors().total(), 0U) << dec.errors().last_message();
  ASSERT_EQ(sink.glove.size(), 1U);
  const GloveSample& s = sink.glove[0];
  EXPECT_EQ(s.device_id, "test-dev");
  EXPECT_EQ(s.host_ns, 42);
  EXPECT_EQ(s.hand, Hand::left);
  EXPECT_EQ(s.present.count(), 14U);
  EXPECT_EQ(s.raw[0], 0x0023);
  EXPECT_EQ(s.raw[1], 4095);
  EXPECT_DOUBLE_EQ(s.normalized[1], 4095.0 / 4096.0);
  EXPECT_EQ(s.raw[static_cast<std::size_t>(GloveSensor::index_near)], 0x0323);
  EXPECT_EQ(s.raw[static_cast<std::size_t>(GloveSensor::little_far)], 0x0D23);
  EXPECT_DOUBLE_EQ(s.normalized[13], 0x0D23 / 4096.0);
  EXPECT_FALSE(s.has(GloveSensor::thumb_palm));  // slot 14 is not a sensor on this glove
  EXPECT_FALSE(s.has(GloveSensor::wrist_bend));
  EXPECT_EQ(s.raw[14], 0.0);
}

TEST(Glove5dt, FiveSensorGloveUsesEveryThirdSlot) {
  Glove5dtDecoder dec(*glove_5dt_model(0x0016));
  CollectingSink sink;
  dec.decode(hid_packet(golden14()), sink);
  ASSERT_EQ(sink.glove.size(), 1U);
  const GloveSample& s = sink.glove[0];
  EXPECT_EQ(s.hand, Hand::right);
  EXPECT_EQ(s.present.count(), 5U);
  EXPECT_EQ(s.raw[static_cast<std::size_t>(GloveSensor::thumb_near)], 0x0023);
  EXPECT_EQ(s.raw[static_cast<std::size_t>(GloveSensor::index_near)], 0x0323);
  EXPECT_EQ(s.raw[static_cast<std::size_t>(GloveSensor::middle_near)], 0x0623);
  EXPECT_EQ(s.raw[static_cast<std::size_t>(GloveSensor::ring_near)], 0x0923);
  EXPECT_EQ(s.raw[static_cast<std::size_t>(GloveSensor::little_near)], 0x0C23);
  EXPECT_FALSE(s.has(GloveSensor::thumb_far));  // slot 1 (4095) is not read
  EXPECT_EQ(s.raw[static_cast<std::size_t>(GloveSensor::thumb_far)], 0.0);
}

TEST(Glove5dt, EncoderIsByteExactAndRoundTrips) {
  const Glove5dtModel m14 = *glove_5dt_model(0x0000);
  GloveSample s;
  for (std::size_t i = 0; i < 14; ++i) {
    s.set(static_cast<GloveSensor>(i), static_cast<double>(0x0100 * i + 0x23), 0.0);
  }
  s.set(GloveSensor::thumb_far, 4095.0, 0.0);
  s.set(GloveSensor::thumb_palm, 1234.0, 0.0);  // not carried by the Ultra: dropped
  const auto bytes = encode_5dt_report(m14, s);
  Bytes expected = golden14();
  for (std::size_t i = 28; i < 64; ++i) expected[i] = 0;
  EXPECT_EQ(Bytes(bytes.begin(), bytes.end()), expected);

  Glove5dtDecoder dec(m14);
  CollectingSink sink;
  dec.decode(hid_packet(Bytes(bytes.begin(), bytes.end())), sink);
  ASSERT_EQ(sink.glove.size(), 1U);
  for (std::size_t i = 0; i < 14; ++i) EXPECT_EQ(sink.glove[0].raw[i], s.raw[i]) << i;
  const auto again = encode_5dt_report(m14, sink.glove[0]);
  EXPECT_EQ(again, bytes);

  // Five-sensor glove: only the near sensors, in slots 0, 3, 6, 9, 12.
  const Glove5dtModel m5 = *glove_5dt_model(0x0011);
  GloveSample five;
  five.set(GloveSensor::thumb_near, 1.0, 0.0);
  five.set(GloveSensor::little_near, 0x0ABC, 0.0);
  five.set(GloveSensor::index_far, 7.0, 0.0);  // not on a 5-sensor glove
  const auto b5 = encode_5dt_report(m5, five);
  Bytes e5(64, 0);
  e5[1] = 0x01;
  e5[24] = 0x0A;
  e5[25] = 0xBC;
  EXPECT_EQ(Bytes(b5.begin(), b5.end()), e5);
  // Saturation and rounding.
  GloveSample wild;
  wild.set(GloveSensor::thumb_near, 1e9, 0.0);
  wild.set(GloveSensor::index_near, -1e9, 0.0);
  wild.set(GloveSensor::middle_near, 2.6, 0.0);
  const auto bw = encode_5dt_report(m5, wild);
  EXPECT_EQ(bw[0], 0x7F);
  EXPECT_EQ(bw[1], 0xFF);
  EXPECT_EQ(bw[6], 0x80);
  EXPECT_EQ(bw[7], 0x00);
  EXPECT_EQ(bw[13], 0x03);
}

TEST(Glove5dt, BadReportsAreCounted) {
  Glove5dtDecoder dec(*glove_5dt_model(0x0000));
  CollectingSink sink;
  dec.decode(hid_packet(Bytes(63, 0)), sink);
  dec.decode(hid_packet(Bytes(65, 0)), sink);
  dec.decode(hid_packet({}), sink);
  Bytes negative(64, 0);
  negative[6] = 0xFF;  // index_near = -1
  negative[7] = 0xFF;
  dec.decode(hid_packet(negative), sink);
  Bytes too_big(64, 0);
  too_big[26] = 0x10;  // slot 13 = 4096
  dec.decode(hid_packet(too_big), sink);
  EXPECT_NE(dec.errors().last_message().find("little_far (slot 13) = 4096"), std::string::npos)
      << dec.errors().last_message();
  dec.decode(hid_packet(Bytes(64, 0), PacketKind::hid_feature), sink);
  EXPECT_TRUE(sink.glove.empty());
  EXPECT_EQ(dec.errors()[DecodeError::too_short], 2U);
  EXPECT_EQ(dec.errors()[DecodeError::too_long], 1U);
  EXPECT_EQ(dec.errors()[DecodeError::out_of_range], 2U);
  EXPECT_EQ(dec.errors()[DecodeError::unsupported], 1U);
  EXPECT_NE(dec.errors().last_message().find("HID input"), std::string::npos)
      << dec.errors().last_message();
  // Permissive mode takes any int16.
  Glove5dtDecoder loose(*glove_5dt_model(0x0000), true);
  loose.decode(hid_packet(negative), sink);
  ASSERT_EQ(sink.glove.size(), 1U);
  EXPECT_EQ(sink.glove[0].raw[3], -1.0);
  EXPECT_DOUBLE_EQ(sink.glove[0].normalized[3], -1.0 / 4096.0);
}

}  // namespace
}  // namespace demtrack
