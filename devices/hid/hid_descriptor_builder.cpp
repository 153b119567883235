#include "devices/hid/hid_descriptor_builder.hpp"

namespace demtrack::hid {

namespace {
constexpr std::uint8_t kMain = 0, kGlobal = 1, kLocal = 2;
}  // namespace

DescriptorBuilder& DescriptorBuilder::item(std::uint8_t type, std::uint8_t tag, std::uint32_t data,
                                           unsigned size) {
  const std::uint8_t code = size == 0 ? 0 : size == 1 ? 1 : size == 2 ? 2 : 3;
  const unsigned bytes = code == 3 ? 4 : code;
  bytes_.push_back(static_cast<std::uint8_t>((tag << 4) | ((type & 0x3U) << 2) | code));
  for (unsigned i = 0; i < bytes; ++i)
    bytes_.push_back(static_cast<std::uint8_t>(data >> (8U * i)));
  return *this;
}

DescriptorBuilder& DescriptorBuilder::raw(std::span<const std::uint8_t> b) {
  bytes_.insert(bytes_.end(), b.begin(), b.end());
  return *this;
}

DescriptorBuilder& DescriptorBuilder::unsigned_item(std::uint8_t type, std::uint8_t tag,
                                                    std::uint64_t value) {
  const unsigned size = value <= 0xFF ? 1 : value <= 0xFFFF ? 2 : 4;
  return item(type, tag, static_cast<std::uint32_t>(value), size);
}

DescriptorBuilder& DescriptorBuilder::signed_item(std::uint8_t type, std::uint8_t tag,
                                                  std::int64_t value) {
  const unsigned size = (value >= -128 && value <= 127)       ? 1
                        : (value >= -32768 && value <= 32767) ? 2
                                                              : 4;
  return item(type, tag, static_cast<std::uint32_t>(value), size);
}

DescriptorBuilder& DescriptorBuilder::usage_page(std::uint16_t page) {
  return unsigned_item(kGlobal, 0x0, page);
}
DescriptorBuilder& DescriptorBuilder::logical_min(std::int32_t v) {
  mins_.logical = v;
  return signed_item(kGlobal, 0x1, v);
}
DescriptorBuilder& DescriptorBuilder::logical_max(std::int64_t v) {
  return mins_.logical < 0 || v < 0 ? signed_item(kGlobal, 0x2, v)
                                    : unsigned_item(kGlobal, 0x2, static_cast<std::uint64_t>(v));
}
DescriptorBuilder& DescriptorBuilder::physical_min(std::int32_t v) {
  mins_.physical = v;
  return signed_item(kGlobal, 0x3, v);
}
DescriptorBuilder& DescriptorBuilder::physical_max(std::int64_t v) {
  return mins_.physical < 0 || v < 0 ? signed_item(kGlobal, 0x4, v)
                                     : unsigned_item(kGlobal, 0x4, static_cast<std::uint64_t>(v));
}
DescriptorBuilder& DescriptorBuilder::unit_exponent(std::int32_t e) {
  if (e >= -8 && e <= 7) return item(kGlobal, 0x5, static_cast<std::uint32_t>(e) & 0xFU, 1);
  return signed_item(kGlobal, 0x5, e);
}
DescriptorBuilder& DescriptorBuilder::unit(std::uint32_t u) {
  return u == 0 ? item(kGlobal, 0x6, 0, 1) : unsigned_item(kGlobal, 0x6, u);
}
DescriptorBuilder& DescriptorBuilder::report_size(std::uint32_t bits) {
  return unsigned_item(kGlobal, 0x7, bits);
}
DescriptorBuilder& DescriptorBuilder::report_id(std::uint8_t id) {
  return unsigned_item(kGlobal, 0x8, id);
}
DescriptorBuilder& DescriptorBuilder::report_count(std::uint32_t count) {
  return unsigned_item(kGlobal, 0x9, count);
}
DescriptorBuilder& DescriptorBuilder::push() {
  pushed_.push_back(mins_);
  return item(kGlobal, 0xA, 0, 0);
}
DescriptorBuilder& DescriptorBuilder::pop() {
  if (!pushed_.empty()) {
    mins_ = pushed_.back();
    pushed_.pop_back();
  }
  return item(kGlobal, 0xB, 0, 0);
}

DescriptorBuilder& DescriptorBuilder::usage(std::uint16_t id) {
  return unsigned_item(kLocal, 0x0, id);
}
DescriptorBuilder& DescriptorBuilder::usage_extended(std::uint32_t extended) {
  return item(kLocal, 0x0, extended, 4);
}
DescriptorBuilder& DescriptorBuilder::usage_min(std::uint16_t id) {
  return unsigned_item(kLocal, 0x1, id);
}
DescriptorBuilder& DescriptorBuilder::usage_max(std::uint16_t id) {
  return unsigned_item(kLocal, 0x2, id);
}
DescriptorBuilder& DescriptorBuilder::delimiter(bool open) {
  return item(kLocal, 0xA, open ? 1 : 0, 1);
}

DescriptorBuilder& DescriptorBuilder::collection(CollectionType type) {
  return item(kMain, 0xA, static_cast<std::uint8_t>(type), 1);
}
DescriptorBuilder& DescriptorBuilder::end_collection() { return item(kMain, 0xC, 0, 0); }
DescriptorBuilder& DescriptorBuilder::input(std::uint32_t f) {
  return unsigned_item(kMain, 0x8, f);
}
DescriptorBuilder& DescriptorBuilder::output(std::uint32_t f) {
  return unsigned_item(kMain, 0x9, f);
}
DescriptorBuilder& DescriptorBuilder::feature(std::uint32_t f) {
  return unsigned_item(kMain, 0xB, f);
}

}  // namespace demtrack::hid
