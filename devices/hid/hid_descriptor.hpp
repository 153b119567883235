// HID report descriptor parser (USB HID 1.11 §6.2.2) producing a report
// layout: for every (report type, report id) the fields with their bit
// offsets, sizes, usages, logical/physical ranges, units and collection
// path. Follows the Linux parser's interpretation where the spec leaves
// room (signedness of maxima, the 4-bit unit-exponent nibble, the usage
// page applied at the main item), and rejects long items, unbalanced
// collections, pops without push, report id 0 and absurd sizes with a
// message naming the byte offset of the offending item. Where Linux goes
// on, so does the parser, with a DescriptorWarning: a usage range past the
// usage limit is cut to fit (Linux: "ignoring exceeding usage max"; a
// keyboard's Consumer page declared as Usage Minimum 0 … Maximum 0xFFFF).
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace demtrack::hid {

/// The three kinds of report a main item can declare.
enum class ReportType : std::uint8_t { input = 0, output = 1, feature = 2 };

/// Collection types (HID 1.11 §6.2.2.6); values 0x07..0x7F reserved,
/// 0x80..0xFF vendor-defined (kept as the raw byte in Collection::type).
enum class CollectionType : std::uint8_t {
  physical = 0x00,
  application = 0x01,
  logical = 0x02,
  report = 0x03,
  named_array = 0x04,
  usage_switch = 0x05,
  usage_modifier = 0x06,
};

/// Bits of an Input/Output/Feature item's data (HID 1.11 §6.2.2.5).
namespace flags {
inline constexpr std::uint32_t constant = 1U << 0;        ///< else data
inline constexpr std::uint32_t variable = 1U << 1;        ///< else array
inline constexpr std::uint32_t relative = 1U << 2;        ///< else absolute
inline constexpr std::uint32_t wrap = 1U << 3;            ///< else no wrap
inline constexpr std::uint32_t nonlinear = 1U << 4;       ///< else linear
inline constexpr std::uint32_t no_preferred = 1U << 5;    ///< else preferred state
inline constexpr std::uint32_t null_state = 1U << 6;      ///< out-of-range value means "no data"
inline constexpr std::uint32_t volatile_ = 1U << 7;       ///< output/feature only
inline constexpr std::uint32_t buffered_bytes = 1U << 8;  ///< else bit field
}  // namespace flags

/// Builds a 32-bit extended usage (page << 16 | id), the form all usages
/// take after parsing.
constexpr std::uint32_t usage(std::uint16_t page, std::uint16_t id) {
  return (static_cast<std::uint32_t>(page) << 16) | id;
}

/// One collection opened by a Collection item.
struct Collection {
  std::uint8_t type = 0;    ///< CollectionType value (raw byte)
  std::uint32_t usage = 0;  ///< the collection's (first) usage, extended; 0 if none
  int parent = -1;          ///< index into ReportDescriptor::collections, -1 at top level
  std::size_t offset = 0;   ///< byte offset of the Collection item in the descriptor
};

/// One Input/Output/Feature main item: `count` elements of `size` bits.
struct Field {
  ReportType type = ReportType::input;
  std::uint8_t report_id = 0;    ///< 0 for unnumbered descriptors
  std::uint32_t bit_offset = 0;  ///< from the first data bit (after the report-id byte)
  std::uint32_t size = 0;        ///< Report Size, bits per element (1..256)
  std::uint32_t count = 0;       ///< Report Count, number of elements
  std::uint32_t flags = 0;       ///< hid::flags bits
  /// Variable fields: usage of element i is usages[min(i, usages.size()-1)] (the
  /// last usage repeats, HID 1.11 §6.2.2.8). Array fields: the usages the
  /// element values index (value - logical_min selects one). Extended form.
  std::vector<std::uint32_t> usages;
  std::int64_t logical_min = 0;
  std::int64_t logical_max = 0;
  std::int64_t physical_min = 0;
  std::int64_t physical_max = 0;
  std::uint32_t unit = 0;          ///< Unit item value as read (little-endian), 0 = none
  std::int32_t unit_exponent = 0;  ///< power of ten, decoded from the 4-bit nibble
  /// Indices into ReportDescriptor::collections, outermost first.
  std::vector<int> collection_path;
  std::size_t offset = 0;  ///< byte offset of the main item in the descriptor

  bool is_constant() const { return (flags & flags::constant) != 0; }
  bool is_variable() const { return (flags & flags::variable) != 0; }
  bool is_relative() const { return (flags & flags::relative) != 0; }
  bool has_null_state() const { return (flags & flags::null_state) != 0; }
  /// Elements are two's complement exactly when the logical minimum is negative.
  bool is_signed() const { return logical_min < 0; }
  /// Usage of element `i` of a variable field (0 if the field has none).
  std::uint32_t element_usage(std::uint32_t i) const {
    if (usages.empty()) return 0;
    return usages[i < usages.size() ? i : usages.size() - 1];
  }
  std::uint32_t element_bit_offset(std::uint32_t i) const { return bit_offset + i * size; }
};

/// All fields of one report (one type, one id), in descriptor order.
struct Report {
  ReportType type = ReportType::input;
  std::uint8_t id = 0;
  std::uint32_t bit_length = 0;     ///< data bits, excluding the report-id byte
  std::vector<std::size_t> fields;  ///< indices into ReportDescriptor::fields
};

/// Input the parser accepted as Linux does although it is not as declared.
struct DescriptorWarning {
  std::size_t offset = 0;  ///< byte offset of the item
  std::string message;
};

/// The parsed layout of a whole descriptor.
struct ReportDescriptor {
  bool numbered = false;  ///< Report IDs declared: byte 0 of every report is the id
  std::vector<Collection> collections;
  std::vector<Field> fields;
  std::vector<Report> reports;
  std::size_t ignored_items = 0;            ///< reserved items skipped, as Linux does
  std::vector<DescriptorWarning> warnings;  ///< every tolerated item, in descriptor order

  const Report* find(ReportType type, std::uint8_t id) const;
  /// Bytes of a report as it travels through hidapi: data bytes rounded up,
  /// plus the id byte when numbered (feature reports always carry it, see
  /// PROTOCOLS.md §6; pass `with_id` to ask for that form).
  std::size_t byte_length(const Report& report, bool with_id) const {
    return (report.bit_length + 7U) / 8U + (with_id ? 1U : 0U);
  }
  /// Does any collection on `field`'s path carry `collection_usage`?
  bool within(const Field& field, std::uint32_t collection_usage) const;
};

/// Limits that keep a lying descriptor from exhausting memory. The Linux
/// values where it has them (HID_MAX_USAGES, 256-bit Report Size,
/// HID_MAX_BUFFER_SIZE).
struct ParseLimits {
  std::uint32_t max_report_size_bits = 256;
  std::uint32_t max_report_count = 12288;
  std::uint32_t max_usages_per_item = 12288;
  std::uint32_t max_report_bytes = 16384;
  std::uint32_t max_collection_depth = 64;
  std::uint32_t max_push_depth = 16;
  std::uint32_t max_fields = 4096;
  /// Usages kept over all fields: bounds memory when every field repeats a huge range.
  std::uint32_t max_total_usages = 262144;
};

/// Outcome of parsing: a descriptor, or the first error with its offset.
struct ParseResult {
  std::optional<ReportDescriptor> descriptor;
  std::size_t error_offset = 0;  ///< byte offset of the offending item
  std::string error;             ///< e.g. "long item at offset 12: long items are not supported"
  bool ok() const { return descriptor.has_value(); }
};

/// Parses a complete report descriptor.
ParseResult parse_report_descriptor(std::span<const std::uint8_t> bytes,
                                    const ParseLimits& limits = {});

}  // namespace demtrack::hid
