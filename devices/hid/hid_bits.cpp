#include "devices/hid/hid_bits.hpp"

namespace demtrack::hid {

namespace {
bool fits(std::size_t bytes, std::uint64_t bit_offset, unsigned bit_count) {
  if (bit_count > 64) return false;
  const std::uint64_t total_bits = static_cast<std::uint64_t>(bytes) * 8U;
  return bit_offset <= total_bits && bit_count <= total_bits - bit_offset;
}
}  // namespace

bool extract_bits(std::span<const std::uint8_t> data, std::uint64_t bit_offset, unsigned bit_count,
                  std::uint64_t& out) {
  if (!fits(data.size(), bit_offset, bit_count)) return false;
  std::uint64_t value = 0;
  unsigned done = 0;
  std::uint64_t bit = bit_offset;
  while (done < bit_count) {
    const std::size_t byte = static_cast<std::size_t>(bit / 8U);
    const unsigned shift = static_cast<unsigned>(bit % 8U);
    const unsigned take = (8U - shift) < (bit_count - done) ? (8U - shift) : (bit_count - done);
    const std::uint64_t chunk =
        (static_cast<std::uint64_t>(data[byte]) >> shift) & ((1U << take) - 1U);
    value |= chunk << done;
    done += take;
    bit += take;
  }
  out = value;
  return true;
}

bool insert_bits(std::span<std::uint8_t> data, std::uint64_t bit_offset, unsigned bit_count,
                 std::uint64_t value) {
  if (!fits(data.size(), bit_offset, bit_count)) return false;
  unsigned done = 0;
  std::uint64_t bit = bit_offset;
  while (done < bit_count) {
    const std::size_t byte = static_cast<std::size_t>(bit / 8U);
    const unsigned shift = static_cast<unsigned>(bit % 8U);
    const unsigned take = (8U - shift) < (bit_count - done) ? (8U - shift) : (bit_count - done);
    const unsigned mask = ((1U << take) - 1U) << shift;
    const unsigned chunk = static_cast<unsigned>((value >> done) & ((1U << take) - 1U)) << shift;
    data[byte] = static_cast<std::uint8_t>((data[byte] & ~mask) | chunk);
    done += take;
    bit += take;
  }
  return true;
}

}  // namespace demtrack::hid
