// Big-endian load/store helpers shared by the Xbus codec files.
#pragma once

#include <cstdint>
#include <vector>

namespace demtrack::xbus {

inline std::uint16_t load_be16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>((p[0] << 8) | p[1]);
}
inline std::uint32_t load_be32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) |
         std::uint32_t{p[3]};
}
inline std::uint64_t load_be64(const std::uint8_t* p) {
  return (std::uint64_t{load_be32(p)} << 32) | load_be32(p + 4);
}
inline void store_be16(std::uint16_t v, std::vector<std::uint8_t>& out) {
  out.push_back(static_cast<std::uint8_t>(v >> 8));
  out.push_back(static_cast<std::uint8_t>(v));
}
inline void store_be32(std::uint32_t v, std::vector<std::uint8_t>& out) {
  store_be16(static_cast<std::uint16_t>(v >> 16), out);
  store_be16(static_cast<std::uint16_t>(v), out);
}
inline void store_be64(std::uint64_t v, std::vector<std::uint8_t>& out) {
  store_be32(static_cast<std::uint32_t>(v >> 32), out);
  store_be32(static_cast<std::uint32_t>(v), out);
}

}  // namespace demtrack::xbus
