// OSC 1.0 decoding, for our test receivers and tools (the product only
// sends). Strict: every length, padding and type tag is checked, and a
// malformed packet gives a specific message instead of a partial result.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

namespace demtrack::daemon::osc {

/// A decoded argument. Strings own their bytes; blobs too.
struct DecodedTimeTag {
  std::uint64_t value = 0;
};
using DecodedArg = std::variant<std::int32_t, float, std::string, std::vector<std::uint8_t>,
                                std::int64_t, double, DecodedTimeTag, bool>;

struct DecodedMessage {
  std::string address;
  std::string type_tags;  ///< without the leading ','
  std::vector<DecodedArg> args;
};

/// A packet flattened: its messages in wire order, nested bundles opened.
struct DecodedPacket {
  bool is_bundle = false;
  std::uint64_t time_tag =
      1;  ///< of the outermost bundle (1 = immediately, also for a bare message)
  std::vector<DecodedMessage> messages;
};

struct DecodeResult {
  std::optional<DecodedPacket> packet;
  std::string error;  ///< set when packet is empty: what was wrong, at which byte
};

/// Decodes one OSC packet (a UDP datagram's payload). Nested bundles are
/// flattened up to `max_depth` levels.
DecodeResult decode_packet(std::span<const std::uint8_t> bytes, int max_depth = 8);

}  // namespace demtrack::daemon::osc
