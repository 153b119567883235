// Bit-field access for HID reports: fields are packed LSB-first into a
// little-endian bit stream (HID 1.11 §5.8, §8.4), so bit b of the report
// is bit (b % 8) of byte (b / 8). Fields may start and end anywhere.
#pragma once

#include <cstdint>
#include <span>

namespace demtrack::hid {

/// Reads `bit_count` (0..64) bits starting at `bit_offset` as an unsigned
/// value, the first bit of the stream landing in bit 0 of the result.
/// Returns false (and leaves `out` alone) when the field does not lie
/// entirely within `data` or `bit_count` > 64.
bool extract_bits(std::span<const std::uint8_t> data, std::uint64_t bit_offset, unsigned bit_count,
                  std::uint64_t& out);

/// Writes the low `bit_count` (0..64) bits of `value` at `bit_offset`,
/// leaving all other bits of `data` untouched. Returns false (writing
/// nothing) when the field does not fit in `data` or `bit_count` > 64.
bool insert_bits(std::span<std::uint8_t> data, std::uint64_t bit_offset, unsigned bit_count,
                 std::uint64_t value);

/// Two's-complement sign extension of the low `bit_count` bits (1..64).
constexpr std::int64_t sign_extend(std::uint64_t value, unsigned bit_count) {
  if (bit_count == 0) return 0;
  if (bit_count >= 64) return static_cast<std::int64_t>(value);
  const std::uint64_t mask = (std::uint64_t{1} << bit_count) - 1;
  const std::uint64_t sign = std::uint64_t{1} << (bit_count - 1);
  value &= mask;
  // (v ^ sign) - sign maps [sign, 2*sign) onto [-sign, 0) without UB.
  return static_cast<std::int64_t>(value ^ sign) - static_cast<std::int64_t>(sign);
}

}  // namespace demtrack::hid
