// Writes HID report descriptors item by item (for tests and the
// simulator's devices), choosing the shortest data size for every value
// the way hand-written descriptors do. It writes exactly what it is told:
// it does not check the result is a sensible descriptor (tests build
// broken ones on purpose); parse_report_descriptor() does that.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "devices/hid/hid_descriptor.hpp"

namespace demtrack::hid {

class DescriptorBuilder {
 public:
  // ---- global items ----
  DescriptorBuilder& usage_page(std::uint16_t page);
  DescriptorBuilder& logical_min(std::int32_t v);
  /// Encoded unsigned when the current logical minimum is >= 0 (so 255 is
  /// one byte 0xFF), signed otherwise, matching how parsers read it back.
  DescriptorBuilder& logical_max(std::int64_t v);
  DescriptorBuilder& physical_min(std::int32_t v);
  DescriptorBuilder& physical_max(std::int64_t v);
  /// Power of ten; -8..7 is written as the 4-bit nibble (-2 → 0x0E).
  DescriptorBuilder& unit_exponent(std::int32_t exponent);
  /// Raw Unit value, written little-endian in the fewest bytes.
  DescriptorBuilder& unit(std::uint32_t unit);
  DescriptorBuilder& report_size(std::uint32_t bits);
  DescriptorBuilder& report_count(std::uint32_t count);
  DescriptorBuilder& report_id(std::uint8_t id);
  DescriptorBuilder& push();
  DescriptorBuilder& pop();

  // ---- local items ----
  /// A 16-bit usage id on the current page (1 or 2 bytes).
  DescriptorBuilder& usage(std::uint16_t id);
  /// A 4-byte extended usage carrying its page (page << 16 | id).
  DescriptorBuilder& usage_extended(std::uint32_t extended);
  DescriptorBuilder& usage_min(std::uint16_t id);
  DescriptorBuilder& usage_max(std::uint16_t id);
  DescriptorBuilder& delimiter(bool open);

  // ---- main items ----
  DescriptorBuilder& collection(CollectionType type);
  DescriptorBuilder& end_collection();
  /// `item_flags` from hid::flags (data/constant, array/variable, ...).
  DescriptorBuilder& input(std::uint32_t item_flags);
  DescriptorBuilder& output(std::uint32_t item_flags);
  DescriptorBuilder& feature(std::uint32_t item_flags);

  /// Any short item with data of exactly `size` bytes (0, 1, 2 or 4).
  /// `type`: 0 main, 1 global, 2 local, 3 reserved.
  DescriptorBuilder& item(std::uint8_t type, std::uint8_t tag, std::uint32_t data, unsigned size);
  /// Raw bytes appended as they are (long items, truncated items).
  DescriptorBuilder& raw(std::span<const std::uint8_t> bytes);

  const std::vector<std::uint8_t>& bytes() const { return bytes_; }

 private:
  DescriptorBuilder& unsigned_item(std::uint8_t type, std::uint8_t tag, std::uint64_t value);
  DescriptorBuilder& signed_item(std::uint8_t type, std::uint8_t tag, std::int64_t value);

  struct Mins {
    std::int64_t logical = 0;
    std::int64_t physical = 0;
  };
  Mins mins_;
  std::vector<Mins> pushed_;
  std::vector<std::uint8_t> bytes_;
};

}  // namespace demtrack::hid
