// libFuzzer: arbitrary text as a device profile. It must load or give
// errors that name a line, never both, never crash.
#include <cstdlib>
#include <string_view>

#include "devices/profiles/device_profile.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const auto r = demtrack::parse_profile(text, "/fuzz/profiles/f.toml");
  if (r.profile.has_value() == !r.errors.empty()) std::abort();
  for (const auto& e : r.errors) {
    if (e.message.empty()) std::abort();
  }
  return 0;
}
