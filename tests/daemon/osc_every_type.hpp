// One OSC message with every argument type our encoder writes, shared by
// the liblo conformance test and the osc.js conformance writer so both
// third-party readers are handed the same values.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

#include "daemon/outputs/vmc/osc_message.hpp"

namespace demtrack::daemon::test {

inline constexpr std::string_view kEveryTypeAddress = "/demtrack/all-types";
inline constexpr std::array<std::uint8_t, 5> kEveryTypeBlob = {9, 8, 7, 6, 5};
/// A time tag with its fraction's top bit set (a sign-extension trap).
inline constexpr std::uint64_t kEveryTypeBundleTag =
    (std::uint64_t{3900000000} << 32) | 0x80000000u;

/// i f s b h d t T F; the string holds a quote for JSON-escaping readers.
inline std::array<osc::Arg, 9> every_type_args() {
  return {std::int32_t{-7},
          0.1f,
          osc::Str{"Left\"Hand"},
          osc::Blob{kEveryTypeBlob},
          std::int64_t{-9000000000123},
          3.141592653589793,
          osc::TimeTag{(std::uint64_t{3900000000} << 32) | 5},
          true,
          false};
}

}  // namespace demtrack::daemon::test
