#include "sim/devices/sim_device_xbus.hpp"

namespace demtrack::sim {

SimXbusDevice::SimXbusDevice(xbus::OutputConfiguration stored, double earth_field_ut,
                             std::uint64_t seed, XbusTransferOptions options)
    : responder_(std::move(stored), true),
      earth_field_ut_(earth_field_ut > 0 ? earth_field_ut : 1.0),
      rng_(seed),
      options_(options) {}

std::string SimXbusDevice::emit(ImuSample sample, double sample_t, SimLink& link,
                                std::vector<Packet>& out, ImuSample* sent) {
  if (sample.mag && sample.mag_unit == MagUnit::microtesla) {
    sample.mag = *sample.mag / earth_field_ut_;
    sample.mag_unit = MagUnit::normalized;
  }
  sample.status.raw = kSimXbusStatus;
  std::string error;
  const auto message = responder_.measurement(sample, error);
  if (!message) return error;
  bytes_.clear();
  xbus::encode(*message, bytes_);
  // Draw the split decision for every message, so one message's outcome
  // does not shift the stream of later ones.
  const double u = rng_.uniform();
  const std::size_t at = 1 + static_cast<std::size_t>(rng_.next() % (bytes_.size() - 1));
  const double delay = rng_.uniform(options_.split_delay_min_s, options_.split_delay_max_s);
  const auto push = [&](std::vector<std::uint8_t> part, double after) {
    Packet p = link.make(sample_t, after, std::move(part));
    p.endpoint = options_.endpoint;
    out.push_back(std::move(p));
  };
  if (u < options_.split_fraction) {
    push({bytes_.begin(), bytes_.begin() + static_cast<std::ptrdiff_t>(at)}, 0.0);
    push({bytes_.begin() + static_cast<std::ptrdiff_t>(at), bytes_.end()}, delay);
  } else {
    push(bytes_, 0.0);
  }
  if (sent != nullptr) *sent = sample;
  return {};
}

}  // namespace demtrack::sim
