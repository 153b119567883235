// Generic DBC-driven CAN codec: frame bytes <-> named physical values,
// for any dbc::Database. Bit layout per PROTOCOLS.md §5: LSB0 bit
// numbering; Intel (@1) signals start at their LSB and run upward;
// Motorola (@0) signals start at their MSB and run in sawtooth order,
// which is contiguous in MSB0 numbering (msb0 = 8·(b/8) + 7 − b%8).
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>
#include <vector>

#include "devices/dbc/dbc_database.hpp"
#include "devices/decoder.hpp"

namespace demtrack::dbc {

/// The raw bits of `signal` in `data` (zero-extended). Precondition: the
/// signal fits `data` (the parser checks against the message size and
/// the codec checks the frame length).
std::uint64_t extract_raw(std::span<const std::uint8_t> data, const Signal& signal);
/// Writes the low `signal.length` bits of `raw` into `data`, leaving
/// every other bit as it was.
void insert_raw(std::span<std::uint8_t> data, const Signal& signal, std::uint64_t raw);

/// raw bits -> physical value (sign extension, float reinterpretation,
/// factor and offset). May be NaN/inf only for float signals.
double to_physical(const Signal& signal, std::uint64_t raw);
/// physical value -> raw bits, rounding to the nearest step. Empty string
/// on success, else why the value cannot be represented.
std::string to_raw(const Signal& signal, double physical, std::uint64_t& raw);

/// One decoded signal.
struct SignalValue {
  const Signal* signal = nullptr;
  std::uint64_t raw = 0;  ///< bits as sent (zero-extended)
  double value = 0.0;     ///< physical value, in signal->unit
};

/// A named physical value to encode.
using NamedValue = std::pair<std::string_view, double>;

class Codec {
 public:
  /// Keeps a reference to `db`, which must outlive the codec.
  explicit Codec(const Database& db);

  const Database& database() const { return db_; }
  /// Message for a Linux can_id (extended flag respected), or nullptr.
  const Message* message(std::uint32_t can_id) const;

  /// Decodes one frame into `out` (cleared first): every signal that is
  /// present given the frame's multiplexer values, in DBC order. Returns
  /// false with the error counted for an id not in the database
  /// (`unknown_id`), a data length other than the message size
  /// (`bad_length`), a remote frame (`unsupported`) or a NaN/inf float
  /// signal (`non_finite`).
  bool decode(std::uint32_t can_id, std::span<const std::uint8_t> data,
              std::vector<SignalValue>& out, DecodeErrors& errors) const;

  /// Encodes `values` into a frame of message.size bytes in `out`. Every
  /// signal present under the given multiplexer values must be given,
  /// and no other. Empty string on success, else what is wrong.
  std::string encode(const Message& message, std::span<const NamedValue> values,
                     std::vector<std::uint8_t>& out) const;

 private:
  const Database& db_;
  std::unordered_map<std::uint32_t, const Message*> by_id_;
};

/// True when signal `index` of `message` is present given the raw values
/// of its multiplexers (`raw_of(i)` returns signal i's raw bits).
template <typename RawOf>
bool signal_active(const Message& message, std::size_t index, RawOf&& raw_of) {
  const Signal* s = &message.signals[index];
  while (s->multiplexer >= 0) {
    const auto mux = static_cast<std::size_t>(s->multiplexer);
    const std::uint64_t v = raw_of(mux);
    bool hit = false;
    for (const auto& r : s->mux_ranges) hit = hit || (v >= r.low && v <= r.high);
    if (!hit) return false;
    s = &message.signals[mux];
  }
  return true;
}

}  // namespace demtrack::dbc
