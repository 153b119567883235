#include "sim/devices/glove_model.hpp"

#include <algorithm>
#include <cmath>

namespace demtrack::sim {
namespace {

using S = GloveSensor;

}  // namespace

GloveModel::GloveModel(std::bitset<kGloveSensorCount> sensors, GloveErrors errors,
                       std::uint64_t seed)
    : sensors_(sensors), errors_(errors), rng_(seed) {
  for (std::size_t i = 0; i < kGloveSensorCount; ++i) {
    gain_[i] = 1.0 + rng_.normal() * errors_.gain_spread;
    offset_[i] = rng_.normal() * errors_.offset_spread;
  }
}

std::optional<std::array<double, kGloveSensorCount>> GloveModel::read(const anat::HandAngles& hand,
                                                                      const anat::ArmAngles& arm) {
  std::array<double, kGloveSensorCount> out{};
  const double full = std::ldexp(1.0, errors_.adc_bits) - 1.0;
  // Draw every random number whether or not the report is dropped, so the
  // stream after a dropout does not depend on it.
  std::array<double, kGloveSensorCount> noise{};
  for (double& n : noise) n = rng_.normal() * errors_.noise;
  const bool dropped = rng_.uniform() < errors_.dropout;
  for (std::size_t i = 0; i < kGloveSensorCount; ++i) {
    const auto sensor = static_cast<S>(i);
    if (!sensors_.test(i)) continue;
    const auto angle = fusion::sensor_angle(sensor, hand, arm);
    if (!angle) continue;
    const fusion::SensorSpan span = fusion::nominal_span(sensor);
    auto scaled = [&](double a) { return (a - span.at_zero) / (span.at_full - span.at_zero); };
    double x = scaled(*angle);
    const auto other = fusion::glove_neighbour(sensor);
    if (other != sensor) {
      if (const auto n = fusion::sensor_angle(other, hand, arm)) {
        x += errors_.cross_talk * scaled(*n);
      }
    }
    // Response: gain, offset, a quadratic bend (flex sensors stiffen).
    double y =
        offset_[i] + gain_[i] * (x + errors_.nonlinearity * x * x) / (1 + errors_.nonlinearity);
    // Hysteresis as backlash: the output follows only once the input has
    // moved more than the dead band away from where it stopped.
    if (!primed_[i]) {
      held_[i] = y;
      primed_[i] = true;
    }
    held_[i] = std::clamp(held_[i], y - errors_.hysteresis, y + errors_.hysteresis);
    y = held_[i] + noise[i];
    out[i] = std::round(std::clamp(y, 0.0, 1.0) * full) / full;
  }
  if (dropped) return std::nullopt;
  return out;
}

std::bitset<kGloveSensorCount> glove_5dt_14_sensors() {
  std::bitset<kGloveSensorCount> b;
  for (std::size_t i = 0; i < 14; ++i) b.set(i);
  return b;
}

std::bitset<kGloveSensorCount> glove_5dt_5_sensors() {
  std::bitset<kGloveSensorCount> b;
  for (const S s : {S::thumb_near, S::index_near, S::middle_near, S::ring_near, S::little_near}) {
    b.set(static_cast<std::size_t>(s));
  }
  return b;
}

}  // namespace demtrack::sim
