#include "sim/devices/sim_device_5dt.hpp"

#include <algorithm>
#include <cmath>

namespace demtrack::sim {

Sim5dtGlove::Sim5dtGlove(Glove5dtModel model, GloveErrors errors, std::uint64_t seed)
    : model_(model),
      glove_(model.sensors == 5 ? glove_5dt_5_sensors() : glove_5dt_14_sensors(), errors, seed) {
  sample_.hand = model.hand;
}

std::optional<std::array<std::uint8_t, k5dtReportBytes>> Sim5dtGlove::report(
    const anat::HandAngles& hand, const anat::ArmAngles& arm, GloveSample* encoded) {
  const auto read = glove_.read(hand, arm);
  if (!read) return std::nullopt;
  sample_.present.reset();
  for (const Glove5dtChannel& c : glove_5dt_channels(model_.sensors)) {
    double v = (*read)[static_cast<std::size_t>(c.sensor)];
    if (!std::isfinite(v)) v = 0;  // never send what no glove could
    // The model quantizes to the 12-bit ADC's 4095 steps of full scale;
    // the report carries that count (0..4095, all the decoder accepts).
    const double raw = std::clamp(std::nearbyint(v * 4095.0), 0.0, 4095.0);
    sample_.set(c.sensor, raw, raw * k5dtScale);
  }
  if (encoded != nullptr) *encoded = sample_;
  return encode_5dt_report(model_, sample_);
}

}  // namespace demtrack::sim
