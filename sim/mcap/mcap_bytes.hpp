// Little-endian encoding and bounds-checked decoding of MCAP's primitive
// types (integers, String, u32-length-prefixed blocks). Internal to
// the MCAP writer, reader and the recording layer's message encodings.
//
// The cursor never reads past its span: every get_* returns false (and
// leaves the cursor failed) instead, so a lying length in a hostile file
// cannot cause an out-of-bounds read or a huge allocation.
#pragma once

#include <concepts>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sim/mcap/mcap_format.hpp"

namespace demtrack::mcap::bytes {

/// The little-endian u64 at `at`; the caller has checked that 8 bytes are
/// there (a record's opcode and length, read before its bounds are known).
inline std::uint64_t le64(std::span<const std::uint8_t> data, std::uint64_t at) {
  std::uint64_t v = 0;
  for (int i = 0; i < 8; ++i)
    v |= static_cast<std::uint64_t>(data[at + static_cast<std::uint64_t>(i)]) << (8 * i);
  return v;
}

/// Appends little-endian values to a byte vector.
class Out {
 public:
  explicit Out(std::vector<std::uint8_t>& buffer) : buf_(buffer) {}

  void u8(std::uint8_t v) { buf_.push_back(v); }
  void u16(std::uint16_t v) { put_le(v, 2); }
  void u32(std::uint32_t v) { put_le(v, 4); }
  void u64(std::uint64_t v) { put_le(v, 8); }
  /// Any unsigned width, by its type.
  template <std::unsigned_integral T>
  void uint(T v) {
    put_le(v, static_cast<int>(sizeof(T)));
  }
  void i64(std::int64_t v) { u64(static_cast<std::uint64_t>(v)); }
  void f64(double v) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    u64(bits);
  }
  void raw(std::span<const std::uint8_t> b) { buf_.insert(buf_.end(), b.begin(), b.end()); }
  void raw(std::string_view s) { buf_.insert(buf_.end(), s.begin(), s.end()); }
  /// MCAP String: u32 length + bytes.
  void str(std::string_view s) {
    u32(static_cast<std::uint32_t>(s.size()));
    raw(s);
  }
  /// Reserves a u32 byte length; end_length32 fills it with the bytes since.
  std::size_t begin_length32() {
    const std::size_t at = buf_.size();
    u32(0);
    return at;
  }
  void end_length32(std::size_t at) {
    const auto n = static_cast<std::uint32_t>(buf_.size() - at - 4);
    for (int i = 0; i < 4; ++i)
      buf_[at + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(n >> (8 * i));
  }
  std::size_t size() const { return buf_.size(); }
  /// The bytes appended since size() was `at`.
  std::span<const std::uint8_t> since(std::size_t at) const {
    return std::span<const std::uint8_t>(buf_).subspan(at);
  }

 private:
  void put_le(std::uint64_t v, int n) {
    for (int i = 0; i < n; ++i) buf_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
  }
  std::vector<std::uint8_t>& buf_;
};

/// Bounds-checked little-endian reader over a span.
class In {
 public:
  explicit In(std::span<const std::uint8_t> data) : data_(data) {}

  std::size_t pos() const { return pos_; }
  std::size_t remaining() const { return data_.size() - pos_; }
  bool failed() const { return failed_; }
  /// The bytes read so far.
  std::span<const std::uint8_t> consumed() const { return data_.first(pos_); }

  /// Any unsigned width, by its type.
  template <std::unsigned_integral T>
  bool uint(T& v) {
    std::uint64_t x = 0;
    if (!get_le(x, static_cast<int>(sizeof(T)))) return false;
    v = static_cast<T>(x);
    return true;
  }
  bool u8(std::uint8_t& v) { return uint(v); }
  bool u16(std::uint16_t& v) { return uint(v); }
  bool u32(std::uint32_t& v) { return uint(v); }
  bool u64(std::uint64_t& v) { return get_le(v, 8); }
  bool i64(std::int64_t& v) {
    std::uint64_t x = 0;
    if (!get_le(x, 8)) return false;
    v = static_cast<std::int64_t>(x);
    return true;
  }
  bool f64(double& v) {
    std::uint64_t x = 0;
    if (!get_le(x, 8)) return false;
    std::memcpy(&v, &x, sizeof v);
    return true;
  }
  /// A view of the next n bytes (no copy).
  bool view(std::uint64_t n, std::span<const std::uint8_t>& out) {
    if (failed_ || n > remaining()) return fail();
    out = data_.subspan(pos_, static_cast<std::size_t>(n));
    pos_ += static_cast<std::size_t>(n);
    return true;
  }
  bool skip(std::uint64_t n) {
    std::span<const std::uint8_t> ignored;
    return view(n, ignored);
  }
  bool str(std::string& s) {
    std::uint32_t n = 0;
    std::span<const std::uint8_t> b;
    if (!u32(n) || !view(n, b)) return false;
    s.assign(b.begin(), b.end());
    return true;
  }
  /// A u32-length-prefixed block (Map, Array) as a sub-cursor.
  bool block32(In& inner) {
    std::uint32_t n = 0;
    std::span<const std::uint8_t> b;
    if (!u32(n) || !view(n, b)) return false;
    inner = In(b);
    return true;
  }

 private:
  bool fail() {
    failed_ = true;
    return false;
  }
  bool get_le(std::uint64_t& v, int n) {
    if (failed_ || remaining() < static_cast<std::size_t>(n)) return fail();
    v = 0;
    for (int i = 0; i < n; ++i)
      v |= static_cast<std::uint64_t>(data_[pos_ + static_cast<std::size_t>(i)]) << (8 * i);
    pos_ += static_cast<std::size_t>(n);
    return true;
  }

  std::span<const std::uint8_t> data_;
  std::size_t pos_ = 0;
  bool failed_ = false;
};

}  // namespace demtrack::mcap::bytes
