// libFuzzer: arbitrary text into the DBC parser; whatever parses must
// decode and re-encode frames of every message without crashing, and the
// tolerated input (warnings) is only ever reported with a database and at
// a real position.
#include <cstdlib>
#include <string_view>

#include "devices/dbc/dbc_codec.hpp"
#include "devices/dbc/dbc_parser.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto r = demtrack::dbc::parse(text);
  if (r.database.has_value() == r.error.has_value()) std::abort();
  if (!r.database && !r.warnings.empty()) std::abort();
  for (const auto& w : r.warnings)
    if (w.line < 1 || w.column < 1 || w.message.empty()) std::abort();
  if (!r.database) return 0;
  const demtrack::dbc::Codec codec(*r.database);
  demtrack::DecodeErrors errors;
  std::vector<demtrack::dbc::SignalValue> values;
  for (const auto& m : r.database->messages) {
    std::vector<std::uint8_t> frame(m.size);
    for (std::size_t i = 0; i < frame.size(); ++i)
      frame[i] = static_cast<std::uint8_t>(0xA5 ^ (i * 37));
    if (!codec.decode(m.can_id(), frame, values, errors)) continue;
    std::vector<demtrack::dbc::NamedValue> named;
    for (const auto& v : values) named.emplace_back(v.signal->name, v.value);
    std::vector<std::uint8_t> again;
    (void)codec.encode(m, named, again);
  }
  return 0;
}
