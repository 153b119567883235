// The host side of one simulated device's connection: when its packets
// arrive (sample time plus a small, seeded transport latency that never
// reorders them), their sequence numbers, and the seeded corruption that
// fault injection applies to a fraction of them.
//
// Time: motion time in s (0 = host time start_ns); Packet::t_ns is host
// CLOCK_MONOTONIC ns.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "drivers/packet.hpp"
#include "sim/motion/rng.hpp"

namespace demtrack::sim {

/// Transport latency from the device's sample instant to the host's
/// receive timestamp, uniform in [min_s, max_s] (s).
struct LinkLatency {
  double min_s = 0.3e-3;
  double max_s = 1.5e-3;
};

class SimLink {
 public:
  SimLink(std::string device_id, Transport transport, PacketKind kind, std::int64_t start_ns,
          LinkLatency latency, std::uint64_t seed);

  /// A packet the device sends `delay_s` after the sample taken at motion
  /// time `sample_t` (s): receive time = start_ns + sample_t + delay_s +
  /// latency, and never earlier than 1 ns after the previous packet of
  /// this link, so a device's packets keep their order. seq is left 0:
  /// deliver() numbers the packets the host actually gets.
  Packet make(double sample_t, double delay_s, std::vector<std::uint8_t> bytes);

  /// Numbers a delivered packet: seq +1 per packet, from 0.
  void deliver(Packet& p) { p.seq = next_seq_++; }
  /// Re-enumeration: sequence numbers start again at 0.
  void restart() { next_seq_ = 0; }

  const std::string& device_id() const { return device_id_; }
  std::uint64_t next_seq() const { return next_seq_; }

 private:
  std::string device_id_;
  Transport transport_;
  PacketKind kind_;
  std::int64_t start_ns_;
  LinkLatency latency_;
  Rng rng_;
  std::int64_t last_ns_;
  bool any_ = false;
  std::uint64_t next_seq_ = 0;
};

/// How fault injection spoils a packet's bytes.
enum class Corruption : std::uint8_t {
  truncated = 0,  ///< cut short (at least one byte removed; may become empty)
  bit_flips,      ///< 1–4 random bits inverted
  bad_checksum,   ///< the last byte (the Xbus checksum; data elsewhere) changed
};
inline constexpr std::size_t kCorruptionCount = 3;

/// Corrupts `bytes` in place with a kind drawn from `rng`, and returns the
/// kind. Empty input stays empty (and is reported as truncated).
Corruption corrupt(std::vector<std::uint8_t>& bytes, Rng& rng);

/// ns from s, rounded to nearest.
std::int64_t to_ns(double seconds);

}  // namespace demtrack::sim
