#include "sim/devices/sim_device_link.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace demtrack::sim {

std::int64_t to_ns(double seconds) {
  return static_cast<std::int64_t>(std::llround(seconds * 1e9));
}

SimLink::SimLink(std::string device_id, Transport transport, PacketKind kind, std::int64_t start_ns,
                 LinkLatency latency, std::uint64_t seed)
    : device_id_(std::move(device_id)),
      transport_(transport),
      kind_(kind),
      start_ns_(start_ns),
      latency_(latency),
      rng_(seed),
      last_ns_(std::numeric_limits<std::int64_t>::min()) {}

Packet SimLink::make(double sample_t, double delay_s, std::vector<std::uint8_t> bytes) {
  Packet p;
  p.device_id = device_id_;
  p.transport = transport_;
  p.kind = kind_;
  const double latency = rng_.uniform(latency_.min_s, latency_.max_s);
  std::int64_t t = start_ns_ + to_ns(sample_t + delay_s + latency);
  // A later sample's jitter plus a short latency may land before the
  // previous packet: a real link delivers in order, so it arrives just after.
  if (any_) t = std::max(t, last_ns_ + 1);
  last_ns_ = t;
  any_ = true;
  p.t_ns = t;
  p.bytes = std::move(bytes);
  return p;
}

Corruption corrupt(std::vector<std::uint8_t>& bytes, Rng& rng) {
  if (bytes.empty()) return Corruption::truncated;
  const auto kind = static_cast<Corruption>(rng.next() % kCorruptionCount);
  switch (kind) {
    case Corruption::truncated: {
      const auto keep = static_cast<std::size_t>(rng.next() % bytes.size());
      bytes.resize(keep);
      break;
    }
    case Corruption::bit_flips: {
      const int flips = 1 + static_cast<int>(rng.next() % 4);
      for (int i = 0; i < flips; ++i) {
        const std::uint64_t bit = rng.next() % (bytes.size() * 8);
        bytes[bit / 8] ^= static_cast<std::uint8_t>(1U << (bit % 8));
      }
      break;
    }
    case Corruption::bad_checksum:
      bytes.back() = static_cast<std::uint8_t>(bytes.back() + 1 + rng.next() % 255);
      break;
  }
  return kind;
}

}  // namespace demtrack::sim
