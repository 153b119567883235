#include "sim/mcap/mcap_format.hpp"

#include <zlib.h>

#include <limits>

namespace demtrack::mcap {

std::string_view to_string(Opcode op) {
  switch (op) {
    case Opcode::header: return "header";
    case Opcode::footer: return "footer";
    case Opcode::schema: return "schema";
    case Opcode::channel: return "channel";
    case Opcode::message: return "message";
    case Opcode::chunk: return "chunk";
    case Opcode::message_index: return "message_index";
    case Opcode::chunk_index: return "chunk_index";
    case Opcode::attachment: return "attachment";
    case Opcode::attachment_index: return "attachment_index";
    case Opcode::statistics: return "statistics";
    case Opcode::metadata: return "metadata";
    case Opcode::metadata_index: return "metadata_index";
    case Opcode::summary_offset: return "summary_offset";
    case Opcode::data_end: return "data_end";
  }
  return "unknown";
}

std::string_view to_string(Compression c) {
  switch (c) {
    case Compression::none: return "";
    case Compression::zstd: return "zstd";
    case Compression::lz4: return "lz4";
  }
  return "unknown";
}

std::uint32_t crc32(std::uint32_t crc, const std::uint8_t* data, std::size_t size) {
  // zlib's crc32 is the same CRC-32 MCAP specifies; it takes uInt lengths,
  // so feed very large buffers in pieces.
  uLong c = crc;
  while (size > 0) {
    const std::size_t n =
        size > std::numeric_limits<uInt>::max() ? std::numeric_limits<uInt>::max() : size;
    c = ::crc32(c, data, static_cast<uInt>(n));
    data += n;
    size -= n;
  }
  return static_cast<std::uint32_t>(c);
}

}  // namespace demtrack::mcap
