// Xbus framing: golden messages computed by hand from the public
// protocol facts, checksum rule, extended length, and stream reassembly
// with split chunks, merged chunks, garbage and corruption.
#include <gtest/gtest.h>

#include <numeric>

#include "devices/xbus/xbus_frame.hpp"

namespace demtrack::xbus {
namespace {

using Bytes = std::vector<std::uint8_t>;

std::vector<Message> drain(StreamReassembler& r) {
  std::vector<Message> out;
  Message m;
  while (r.next(m)) out.push_back(m);
  return out;
}

TEST(XbusFrame, GoToConfigGolden) {
  // 0xFF + 0x30 + 0x00 = 0x12F; checksum = 0x100 - 0x2F = 0xD1.
  EXPECT_EQ(encode(Message{0xFF, mid::kGoToConfig, {}}), (Bytes{0xFA, 0xFF, 0x30, 0x00, 0xD1}));
  // 0xFF + 0x10 = 0x10F; checksum 0xF1.
  EXPECT_EQ(encode(Message{0xFF, mid::kGoToMeasurement, {}}),
            (Bytes{0xFA, 0xFF, 0x10, 0x00, 0xF1}));
}

TEST(XbusFrame, ErrorMessageGolden) {
  // FF + 42 + 01 + 04 = 0x146 -> CS = 0xBA.
  EXPECT_EQ(encode(Message{0xFF, mid::kError, {0x04}}),
            (Bytes{0xFA, 0xFF, 0x42, 0x01, 0x04, 0xBA}));
}

// The checksum sums eight bytes a step: every length (the tail after the
// last full step, the 128-step folds of long messages, the 0xFF bytes
// that fill the lanes fastest) gives what a byte-by-byte sum gives.
TEST(XbusFrame, ChecksumEqualsTheByteByByteSumAtEveryLength) {
  std::uint32_t state = 12345;
  const auto next_byte = [&] {
    state = state * 1103515245U + 12345U;
    return static_cast<std::uint8_t>(state >> 24);
  };
  for (std::size_t n = 0; n <= 2100; ++n) {
    for (const bool all_ff : {false, true}) {
      Bytes data(n);
      for (auto& b : data) b = all_ff ? std::uint8_t{0xFF} : next_byte();
      const std::uint8_t length[1] = {static_cast<std::uint8_t>(n)};
      unsigned s = 0xFFU + 0x36U + length[0];
      for (const auto b : data) s += b;
      const auto want = static_cast<std::uint8_t>(0x100U - (s & 0xFFU));
      ASSERT_EQ(checksum(0xFF, 0x36, length, data), want) << n << " bytes, all 0xff " << all_ff;
    }
  }
}

TEST(XbusFrame, ChecksumMakesSumZero) {
  Bytes data(37);
  std::iota(data.begin(), data.end(), std::uint8_t{200});
  const Bytes wire = encode(Message{0xFF, 0x36, data});
  ASSERT_EQ(wire.size(), 4 + data.size() + 1);
  unsigned s = 0;
  for (std::size_t i = 1; i < wire.size(); ++i) s += wire[i];
  EXPECT_EQ(s % 256, 0U);
}

TEST(XbusFrame, ExtendedLengthAt255) {
  for (const std::size_t n : {254U, 255U, 300U, 2048U}) {
    Bytes data(n, 0x5A);
    const Bytes wire = encode(Message{0xFF, 0x36, data});
    if (n < 255) {
      EXPECT_EQ(wire[3], n);
      EXPECT_EQ(wire.size(), n + 5);
    } else {
      EXPECT_EQ(wire[3], 0xFF);
      EXPECT_EQ(wire[4], n >> 8);
      EXPECT_EQ(wire[5], n & 0xFF);
      EXPECT_EQ(wire.size(), n + 7);
    }
    DecodeErrors errors;
    StreamReassembler r(errors);
    r.feed(wire);
    const auto got = drain(r);
    ASSERT_EQ(got.size(), 1U) << n;
    EXPECT_EQ(got[0].data, data);
    EXPECT_EQ(errors.total(), 0U);
  }
}

TEST(XbusFrame, OneByteChunksAndMergedChunks) {
  Bytes stream;
  for (int i = 0; i < 5; ++i) {
    encode(Message{0xFF, 0x36,
                   Bytes(static_cast<std::size_t>(10 * i + 1), static_cast<std::uint8_t>(i))},
           stream);
  }
  DecodeErrors errors;
  StreamReassembler r(errors);
  std::vector<Message> got;
  for (const auto b : stream) {
    r.feed(std::span<const std::uint8_t>(&b, 1));
    for (auto& m : drain(r)) got.push_back(m);
  }
  ASSERT_EQ(got.size(), 5U);
  for (int i = 0; i < 5; ++i) EXPECT_EQ(got[i].data.size(), static_cast<std::size_t>(10 * i + 1));
  // Everything at once.
  r.feed(stream);
  EXPECT_EQ(drain(r).size(), 5U);
  EXPECT_EQ(errors.total(), 0U);
  EXPECT_EQ(r.pending(), 0U);
}

TEST(XbusFrame, ResyncAfterGarbageCountsOneRun) {
  Bytes stream = {0x00, 0x11, 0x22, 0xFA, 0x01, 0x33};  // junk incl. a preamble with bus id 0x01
  encode(Message{0xFF, 0x31, {}}, stream);
  stream.insert(stream.end(), {0x99, 0x98});
  encode(Message{0xFF, 0x11, {}}, stream);
  DecodeErrors errors;
  StreamReassembler r(errors);
  r.feed(stream);
  const auto got = drain(r);
  ASSERT_EQ(got.size(), 2U);
  EXPECT_EQ(got[0].mid, 0x31);
  EXPECT_EQ(got[1].mid, 0x11);
  EXPECT_EQ(errors[DecodeError::bad_framing], 2U);  // one per junk run
  EXPECT_EQ(errors[DecodeError::bad_checksum], 0U);
}

TEST(XbusFrame, BadChecksumThenValidMessage) {
  Bytes bad = encode(Message{0xFF, 0x36, {1, 2, 3, 4}});
  bad[5] ^= 0x40;  // corrupt a data byte
  Bytes stream = bad;
  encode(Message{0xFF, 0x36, {9, 9}}, stream);
  DecodeErrors errors;
  StreamReassembler r(errors);
  r.feed(stream);
  const auto got = drain(r);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].data, (Bytes{9, 9}));
  EXPECT_EQ(errors[DecodeError::bad_checksum], 1U);
  EXPECT_EQ(errors[DecodeError::bad_framing], 0U);
  EXPECT_NE(errors.last_message().find("checksum"), std::string::npos);
}

TEST(XbusFrame, MessageHiddenBehindFalsePreambleWithLongLength) {
  // A stray FA FF xx 0xF0 claims 240 data bytes; the real message right
  // after it must come out once enough bytes prove the claim false.
  Bytes stream = {0xFA, 0xFF, 0x36, 0xF0};
  encode(Message{0xFF, 0x31, {}}, stream);
  DecodeErrors errors;
  StreamReassembler r(errors);
  r.feed(stream);
  EXPECT_TRUE(drain(r).empty());  // still waiting for 240 bytes
  Bytes filler(300, 0x00);
  r.feed(filler);
  const auto got = drain(r);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].mid, 0x31);
  EXPECT_GE(errors.total(), 1U);
}

TEST(XbusFrame, ExtendedLengthTooLongIsFraming) {
  Bytes stream = {0xFA, 0xFF, 0x36, 0xFF, 0x20, 0x00};  // 8192 > max
  encode(Message{0xFF, 0x3F, {}}, stream);
  DecodeErrors errors;
  StreamReassembler r(errors);
  r.feed(stream);
  const auto got = drain(r);
  ASSERT_EQ(got.size(), 1U);
  EXPECT_EQ(got[0].mid, 0x3F);
  EXPECT_EQ(errors[DecodeError::bad_framing], 1U);
  EXPECT_NE(errors.last_message().find("8192"), std::string::npos);
}

TEST(XbusFrame, ResetDropsPartialMessage) {
  const Bytes wire = encode(Message{0xFF, 0x36, {1, 2, 3}});
  DecodeErrors errors;
  StreamReassembler r(errors);
  r.feed(std::span<const std::uint8_t>(wire.data(), 4));
  EXPECT_EQ(r.pending(), 4U);
  r.reset();
  EXPECT_EQ(r.pending(), 0U);
  r.feed(wire);
  EXPECT_EQ(drain(r).size(), 1U);
}

}  // namespace
}  // namespace demtrack::xbus
