// Xsens Xbus framing (MT Low-Level Communication Protocol): message
// layout, checksum, encoder, and a stream reassembler for USB bulk
// transfers, which split and merge messages arbitrarily.
//
//   FA | BID | MID | LEN | [EXT hi, EXT lo] | DATA | CS
//
// LEN 0..254 is the data length; LEN 0xFF means a big-endian u16 extended
// length follows. All bytes from BID to CS sum to 0 mod 256 (the preamble
// is excluded). PROTOCOLS.md §2.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "devices/decoder.hpp"

namespace demtrack::xbus {

inline constexpr std::uint8_t kPreamble = 0xFA;
/// The only bus id demtrack accepts: the master device (MTi over USB).
inline constexpr std::uint8_t kMasterBusId = 0xFF;
/// LEN value announcing a u16 extended length.
inline constexpr std::uint8_t kExtendedLength = 0xFF;
/// Largest data length accepted (Xsens public SDK: 8192 bytes minus the
/// 7 bytes of an extended header and checksum). Longer lengths are framing
/// errors, which bounds the reassembler's buffer.
inline constexpr std::size_t kMaxDataLength = 8192 - 7;

/// Message ids demtrack uses. An acknowledgement is the request id + 1.
namespace mid {
inline constexpr std::uint8_t kReqDeviceId = 0x00;
inline constexpr std::uint8_t kDeviceId = 0x01;
inline constexpr std::uint8_t kGoToMeasurement = 0x10;
inline constexpr std::uint8_t kGoToMeasurementAck = 0x11;
inline constexpr std::uint8_t kReqProductCode = 0x1C;
inline constexpr std::uint8_t kGoToConfig = 0x30;
inline constexpr std::uint8_t kGoToConfigAck = 0x31;
inline constexpr std::uint8_t kReqData = 0x34;
inline constexpr std::uint8_t kMtData2 = 0x36;
inline constexpr std::uint8_t kWakeUp = 0x3E;
inline constexpr std::uint8_t kWakeUpAck = 0x3F;
inline constexpr std::uint8_t kReset = 0x40;
inline constexpr std::uint8_t kResetAck = 0x41;
inline constexpr std::uint8_t kError = 0x42;
inline constexpr std::uint8_t kSetOutputConfiguration = 0xC0;
inline constexpr std::uint8_t kOutputConfiguration = 0xC1;
}  // namespace mid

/// One Xbus message without preamble, length and checksum.
struct Message {
  std::uint8_t bus_id = kMasterBusId;
  std::uint8_t mid = 0;
  std::vector<std::uint8_t> data;

  bool operator==(const Message&) const = default;
};

/// The checksum byte that makes BID + MID + length bytes + data + CS ≡ 0
/// (mod 256). `length_bytes` are the LEN byte and, if extended, EXT hi/lo.
std::uint8_t checksum(std::uint8_t bus_id, std::uint8_t mid,
                      std::span<const std::uint8_t> length_bytes,
                      std::span<const std::uint8_t> data);

/// Appends the framed message (preamble to checksum) to `out`. Data longer
/// than 254 bytes uses the extended length. Precondition: data.size() <=
/// kMaxDataLength (longer data is truncated to that length, never UB).
void encode(const Message& message, std::vector<std::uint8_t>& out);
std::vector<std::uint8_t> encode(const Message& message);

/// Reassembles Xbus messages from a byte stream fed in arbitrary chunks.
///
/// Resynchronisation: bytes before a preamble, preambles followed by a
/// wrong bus id or an impossible length, and messages with a bad checksum
/// are dropped; scanning resumes at the next 0xFA *after the dropped
/// preamble*, so a valid message hidden inside a corrupt one is found. A
/// contiguous run of dropped bytes counts one `bad_framing` (or one
/// `bad_checksum` when a checksum failure started it).
///
/// A false preamble whose length field points past the end of the buffer
/// holds later messages back until enough bytes arrive to check it
/// (bounded by kMaxDataLength); none are lost.
class StreamReassembler {
 public:
  explicit StreamReassembler(DecodeErrors& errors) : errors_(errors) {}

  /// Appends a chunk of the stream.
  void feed(std::span<const std::uint8_t> bytes);
  /// Extracts the next complete, valid message. False when more bytes
  /// are needed.
  bool next(Message& out);
  /// Bytes buffered but not yet consumed.
  std::size_t pending() const { return buffer_.size() - head_; }
  /// Drops buffered bytes (device reconnected).
  void reset();

 private:
  void compact();

  DecodeErrors& errors_;
  std::vector<std::uint8_t> buffer_;
  std::size_t head_ = 0;
  bool in_junk_ = false;  // inside a run of dropped bytes already counted
};

}  // namespace demtrack::xbus
