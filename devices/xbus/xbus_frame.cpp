#include "devices/xbus/xbus_frame.hpp"

#include <algorithm>
#include <cstring>
#include <string>

#include "devices/hid_text.hpp"

namespace demtrack::xbus {

namespace {

// The bytes' sum mod 256, eight bytes a step (every message of a replay
// is summed): the even and the odd bytes of a word in 16-bit lanes, each
// lane gaining at most 2 × 255 a step, so 128 steps fit before a fold.
std::uint8_t sum(std::span<const std::uint8_t> bytes) {
  constexpr std::uint64_t kLow = 0x00FF00FF00FF00FFULL;
  constexpr std::size_t kStepsPerFold = 128;
  const std::uint8_t* p = bytes.data();
  std::size_t n = bytes.size();
  std::uint64_t total = 0;
  while (n >= 8) {
    const std::size_t steps = std::min(n / 8, kStepsPerFold);
    std::uint64_t lanes = 0;
    for (std::size_t k = 0; k < steps; ++k, p += 8) {
      std::uint64_t w = 0;
      std::memcpy(&w, p, sizeof w);
      lanes += (w & kLow) + ((w >> 8) & kLow);
    }
    n -= steps * 8;
    for (int k = 0; k < 4; ++k) total += (lanes >> (16 * k)) & 0xFFFFU;
  }
  for (; n > 0; --n, ++p) total += *p;
  return static_cast<std::uint8_t>(total);
}

}  // namespace

std::uint8_t checksum(std::uint8_t bus_id, std::uint8_t mid,
                      std::span<const std::uint8_t> length_bytes,
                      std::span<const std::uint8_t> data) {
  const unsigned s = bus_id + mid + sum(length_bytes) + sum(data);
  return static_cast<std::uint8_t>(0x100U - (s & 0xFFU));
}

void encode(const Message& message, std::vector<std::uint8_t>& out) {
  const std::size_t n = std::min(message.data.size(), kMaxDataLength);
  const std::span<const std::uint8_t> data(message.data.data(), n);
  std::uint8_t length_bytes[3];
  std::size_t length_size = 1;
  if (n < kExtendedLength) {
    length_bytes[0] = static_cast<std::uint8_t>(n);
  } else {
    length_bytes[0] = kExtendedLength;
    length_bytes[1] = static_cast<std::uint8_t>(n >> 8);
    length_bytes[2] = static_cast<std::uint8_t>(n);
    length_size = 3;
  }
  const std::span<const std::uint8_t> len(length_bytes, length_size);
  out.reserve(out.size() + 4 + length_size + n);
  out.push_back(kPreamble);
  out.push_back(message.bus_id);
  out.push_back(message.mid);
  out.insert(out.end(), len.begin(), len.end());
  out.insert(out.end(), data.begin(), data.end());
  out.push_back(checksum(message.bus_id, message.mid, len, data));
}

std::vector<std::uint8_t> encode(const Message& message) {
  std::vector<std::uint8_t> out;
  encode(message, out);
  return out;
}

void StreamReassembler::feed(std::span<const std::uint8_t> bytes) {
  compact();
  buffer_.insert(buffer_.end(), bytes.begin(), bytes.end());
}

void StreamReassembler::reset() {
  buffer_.clear();
  head_ = 0;
  in_junk_ = false;
}

void StreamReassembler::compact() {
  // Moving the tail down only when the consumed part dominates keeps
  // feed() amortised O(chunk size).
  if (head_ > 0 && head_ * 2 >= buffer_.size()) {
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(head_));
    head_ = 0;
  }
}

bool StreamReassembler::next(Message& out) {
  // Counts one error per run of dropped bytes; the message is only built
  // for the first byte of a run, so scanning junk stays cheap.
  const auto drop = [this](std::size_t n, DecodeError kind, auto&& why) {
    if (!in_junk_) {
      errors_.count(kind, why());
      in_junk_ = true;
    }
    head_ += n;
  };
  for (;;) {
    const std::uint8_t* p = buffer_.data() + head_;
    const std::size_t avail = buffer_.size() - head_;
    if (avail == 0) return false;
    if (p[0] != kPreamble) {
      const auto* found = std::find(p, p + avail, kPreamble);
      drop(static_cast<std::size_t>(found - p), DecodeError::bad_framing, [] {
        return std::string("Xbus: bytes before the preamble 0xfa dropped while resynchronising");
      });
      continue;
    }
    if (avail < 2) return false;
    if (p[1] != kMasterBusId) {
      drop(1, DecodeError::bad_framing, [&] {
        return "Xbus: bus id " + hid::text::hex(p[1]) + " after preamble, expected 0xff";
      });
      continue;
    }
    if (avail < 4) return false;
    std::size_t header = 4;
    std::size_t length = p[3];
    if (length == kExtendedLength) {
      if (avail < 6) return false;
      length = (static_cast<std::size_t>(p[4]) << 8) | p[5];
      header = 6;
      if (length > kMaxDataLength) {
        drop(1, DecodeError::bad_framing, [&] {
          return "Xbus: extended length " + std::to_string(length) + " exceeds " +
                 std::to_string(kMaxDataLength);
        });
        continue;
      }
    }
    const std::size_t total = header + length + 1;
    if (avail < total) return false;
    const std::uint8_t s = sum(std::span<const std::uint8_t>(p + 1, total - 1));
    if (s != 0) {
      drop(1, DecodeError::bad_checksum, [&] {
        return "Xbus: checksum mismatch in message mid " + hid::text::hex(p[2]) + " (sum " +
               hid::text::hex(s) + ", expected 0x00)";
      });
      continue;
    }
    out.bus_id = p[1];
    out.mid = p[2];
    out.data.assign(p + header, p + header + length);
    head_ += total;
    in_junk_ = false;
    return true;
  }
}

}  // namespace demtrack::xbus
