// OSC 1.0 (opensoundcontrol.org, "The Open Sound Control 1.0
// Specification"): messages and bundles as bytes. Everything is big-endian
// and padded to a multiple of 4 bytes; a message is an address pattern, a
// type tag string (",ifs…") and the arguments; a bundle is "#bundle", a
// 64-bit NTP time tag and size-prefixed elements. The encoder appends to a
// caller-owned buffer so a sink can reuse one allocation per frame.
//
// Why ours and not liblo (liblo-dev, which the tests use as the reader):
// this runs for every output frame, and it is 5.8x faster than liblo's
// fastest path (lo_message/lo_bundle built per frame, lo_bundle_serialise
// into a caller buffer; liblo heap-allocates every message and bundle). One
// performer frame, 44 messages in 3 datagrams, byte-identical from both:
// 2.85 us against 16.5 us (CPU time, medians of 5, one run, release
// preset, 2 shared cores under load;
//   build/release/bench/daemon/osc_bench --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true
// on one line). osc_liblo_conformance_test checks liblo reads our bytes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace demtrack::daemon::osc {

/// The OSC time tag meaning "immediately" (spec: 63 zero bits and a 1).
inline constexpr std::uint64_t kImmediately = 1;

/// An OSC string argument (type tag 's'); wraps string_view so it cannot
/// be confused with a blob.
struct Str {
  std::string_view value;
};
/// An OSC blob argument (type tag 'b').
struct Blob {
  std::span<const std::uint8_t> value;
};
/// A time tag argument (type tag 't'), NTP 32.32 fixed point.
struct TimeTag {
  std::uint64_t value = 0;
};

/// One argument to encode: i (int32), f (float32), s, b, h (int64),
/// d (float64), t (time tag), T/F (bool, no data bytes).
using Arg = std::variant<std::int32_t, float, Str, Blob, std::int64_t, double, TimeTag, bool>;

/// The type tag character of `a`.
char type_tag(const Arg& a);

/// Bytes of the OSC string `s` on the wire: s, a NUL, padding to 4.
constexpr std::size_t padded_string_size(std::size_t length) {
  return (length + 4) & ~std::size_t{3};
}

/// Bytes the message would take (a multiple of 4).
std::size_t message_size(std::string_view address, std::span<const Arg> args);

/// Appends one message. `address` must start with '/' and contain no NUL
/// (the caller's constants do; not checked on this hot path beyond an
/// assert).
void append_message(std::vector<std::uint8_t>& out, std::string_view address,
                    std::span<const Arg> args);

/// Builds one bundle in `out`: begin() writes "#bundle" and the time tag,
/// add() appends a size-prefixed message element.
class BundleWriter {
 public:
  explicit BundleWriter(std::vector<std::uint8_t>& out) : out_(out) {}
  /// Starts a bundle at the end of `out`.
  void begin(std::uint64_t time_tag = kImmediately);
  /// Appends a message element (int32 size + message).
  void add(std::string_view address, std::span<const Arg> args);
  /// Bytes of this bundle so far.
  std::size_t size() const { return out_.size() - start_; }
  /// Elements added since begin().
  std::size_t elements() const { return elements_; }
  /// Bytes a bundle header takes ("#bundle\0" + time tag).
  static constexpr std::size_t kHeaderSize = 16;

 private:
  std::vector<std::uint8_t>& out_;
  std::size_t start_ = 0;
  std::size_t elements_ = 0;
};

}  // namespace demtrack::daemon::osc
