#include "devices/dbc/dbc_codec.hpp"

#include <bit>
#include <cmath>
#include <sstream>

#include "drivers/packet.hpp"

namespace demtrack::dbc {

namespace {

std::uint64_t mask(unsigned length) {
  return length >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << length) - 1;
}

unsigned msb0(unsigned start_bit) { return 8 * (start_bit / 8) + 7 - start_bit % 8; }

// The first (up to) 8 bytes as one little- / big-endian word: the fast
// path for every classic CAN frame.
std::uint64_t load_le(std::span<const std::uint8_t> d) {
  std::uint64_t v = 0;
  const std::size_t n = std::min<std::size_t>(8, d.size());
  for (std::size_t i = 0; i < n; ++i) v |= std::uint64_t{d[i]} << (8 * i);
  return v;
}
std::uint64_t load_be(std::span<const std::uint8_t> d) {
  std::uint64_t v = 0;
  const std::size_t n = std::min<std::size_t>(8, d.size());
  for (std::size_t i = 0; i < n; ++i) v |= std::uint64_t{d[i]} << (56 - 8 * i);
  return v;
}

std::string number(double v) {
  std::ostringstream os;
  os.precision(17);
  os << v;
  return os.str();
}

}  // namespace

std::uint64_t extract_raw(std::span<const std::uint8_t> data, const Signal& s) {
  if (s.order == ByteOrder::little_endian) {
    if (s.start_bit + s.length <= 64) return (load_le(data) >> s.start_bit) & mask(s.length);
    std::uint64_t raw = 0;
    for (unsigned i = 0; i < s.length; ++i) {
      const unsigned bit = s.start_bit + i;
      raw |= std::uint64_t{(data[bit / 8] >> (bit % 8)) & 1U} << i;
    }
    return raw;
  }
  const unsigned p = msb0(s.start_bit);
  if (p + s.length <= 64) return (load_be(data) >> (64 - p - s.length)) & mask(s.length);
  std::uint64_t raw = 0;
  for (unsigned i = 0; i < s.length; ++i) {
    const unsigned k = p + i;
    raw = (raw << 1) | ((data[k / 8] >> (7 - k % 8)) & 1U);
  }
  return raw;
}

void insert_raw(std::span<std::uint8_t> data, const Signal& s, std::uint64_t raw) {
  raw &= mask(s.length);
  if (s.order == ByteOrder::little_endian) {
    for (unsigned i = 0; i < s.length; ++i) {
      const unsigned bit = s.start_bit + i;
      const auto m = static_cast<std::uint8_t>(1U << (bit % 8));
      data[bit / 8] =
          static_cast<std::uint8_t>(((raw >> i) & 1U) ? data[bit / 8] | m : data[bit / 8] & ~m);
    }
    return;
  }
  const unsigned p = msb0(s.start_bit);
  for (unsigned i = 0; i < s.length; ++i) {
    const unsigned k = p + i;
    const auto m = static_cast<std::uint8_t>(1U << (7 - k % 8));
    const bool bit = ((raw >> (s.length - 1 - i)) & 1U) != 0;
    data[k / 8] = static_cast<std::uint8_t>(bit ? data[k / 8] | m : data[k / 8] & ~m);
  }
}

double to_physical(const Signal& s, std::uint64_t raw) {
  double v = 0;
  switch (s.value_type) {
    case ValueType::float32: v = std::bit_cast<float>(static_cast<std::uint32_t>(raw)); break;
    case ValueType::float64: v = std::bit_cast<double>(raw); break;
    case ValueType::integer:
      if (s.is_signed && s.length < 64 && ((raw >> (s.length - 1)) & 1U) != 0) {
        v = static_cast<double>(static_cast<std::int64_t>(raw | ~mask(s.length)));
      } else if (s.is_signed) {
        v = static_cast<double>(static_cast<std::int64_t>(raw));
      } else {
        v = static_cast<double>(raw);
      }
      break;
  }
  return v * s.factor + s.offset;
}

std::string to_raw(const Signal& s, double physical, std::uint64_t& raw) {
  if (!std::isfinite(physical)) return "signal '" + s.name + "': value is NaN or infinite";
  const double scaled = (physical - s.offset) / s.factor;
  switch (s.value_type) {
    case ValueType::float32: {
      const auto f = static_cast<float>(scaled);
      if (!std::isfinite(f))
        return "signal '" + s.name + "': " + number(physical) + " overflows float32";
      raw = std::bit_cast<std::uint32_t>(f);
      return {};
    }
    case ValueType::float64: raw = std::bit_cast<std::uint64_t>(scaled); return {};
    case ValueType::integer: break;
  }
  const double r = std::nearbyint(scaled);
  const int bits = static_cast<int>(s.length);
  const double lo = s.is_signed ? -std::ldexp(1.0, bits - 1) : 0.0;
  const double end = std::ldexp(1.0, s.is_signed ? bits - 1 : bits);  // exclusive, exact
  if (!(r >= lo && r < end)) {
    return "signal '" + s.name + "': " + number(physical) + " gives raw " + number(r) +
           ", outside the " + std::to_string(s.length) + "-bit " +
           (s.is_signed ? "signed" : "unsigned") + " range [" + number(lo) + ", " +
           number(end - 1) + "]";
  }
  raw = s.is_signed ? static_cast<std::uint64_t>(static_cast<std::int64_t>(r)) & mask(s.length)
                    : static_cast<std::uint64_t>(r);
  return {};
}

Codec::Codec(const Database& db) : db_(db) {
  for (const auto& m : db.messages) by_id_.emplace(m.can_id(), &m);
}

const Message* Codec::message(std::uint32_t can_id) const {
  const auto it = by_id_.find(can_id & (kCanEffFlag | kCanEffMask));
  return it == by_id_.end() ? nullptr : it->second;
}

bool Codec::decode(std::uint32_t can_id, std::span<const std::uint8_t> data,
                   std::vector<SignalValue>& out, DecodeErrors& errors) const {
  out.clear();
  if ((can_id & kCanRtrFlag) != 0) {
    errors.count(DecodeError::unsupported, "CAN remote frame carries no signals");
    return false;
  }
  const Message* m = message(can_id);
  if (m == nullptr) {
    errors.count(DecodeError::unknown_id, "CAN id " + std::to_string(can_id & kCanEffMask) +
                                              ((can_id & kCanEffFlag) ? " (extended)" : "") +
                                              " is not in the DBC");
    return false;
  }
  if (data.size() != m->size) {
    errors.count(DecodeError::bad_length, "CAN message '" + m->name + "' has " +
                                              std::to_string(data.size()) +
                                              " data bytes, DBC says " + std::to_string(m->size));
    return false;
  }
  const auto raw_of = [&](std::size_t i) { return extract_raw(data, m->signals[i]); };
  for (std::size_t i = 0; i < m->signals.size(); ++i) {
    const Signal& s = m->signals[i];
    if (s.multiplexer >= 0 && !signal_active(*m, i, raw_of)) continue;
    SignalValue v;
    v.signal = &s;
    v.raw = extract_raw(data, s);
    v.value = to_physical(s, v.raw);
    if (!std::isfinite(v.value)) {
      errors.count(DecodeError::non_finite,
                   "CAN message '" + m->name + "' signal '" + s.name + "' is NaN or infinite");
      out.clear();
      return false;
    }
    out.push_back(v);
  }
  return true;
}

std::string Codec::encode(const Message& m, std::span<const NamedValue> values,
                          std::vector<std::uint8_t>& out) const {
  std::vector<std::uint64_t> raws(m.signals.size(), 0);
  std::vector<bool> given(m.signals.size(), false);
  for (const auto& [name, value] : values) {
    const int i = m.signal_index(name);
    if (i < 0) return "message '" + m.name + "' has no signal '" + std::string(name) + "'";
    const auto k = static_cast<std::size_t>(i);
    if (given[k]) return "signal '" + std::string(name) + "' given twice";
    const std::string why = to_raw(m.signals[k], value, raws[k]);
    if (!why.empty()) return why;
    given[k] = true;
  }
  const auto raw_of = [&](std::size_t i) { return raws[i]; };
  for (std::size_t i = 0; i < m.signals.size(); ++i) {
    const bool active = signal_active(m, i, raw_of);
    // A multiplexer must be known before its signals can be judged.
    if (active && !given[i])
      return "signal '" + m.signals[i].name + "' of '" + m.name + "' not given";
    if (!active && given[i]) {
      return "signal '" + m.signals[i].name + "' is not present for the given multiplexer value";
    }
  }
  out.assign(m.size, 0);
  for (std::size_t i = 0; i < m.signals.size(); ++i) {
    if (given[i]) insert_raw(out, m.signals[i], raws[i]);
  }
  return {};
}

}  // namespace demtrack::dbc
