// A simulated 5DT Data Glove Ultra: the bend-sensor model of
// glove_model.hpp read out as the glove's 64-byte USB HID input reports
// (devices/glove_5dt/glove_5dt.hpp, PROTOCOLS.md §1). The glove has no counter and
// no clock of its own: a report carries only the sensor values.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "devices/glove_5dt/glove_5dt.hpp"
#include "fusion/anatomy.hpp"
#include "sim/devices/glove_model.hpp"

namespace demtrack::sim {

class Sim5dtGlove {
 public:
  /// The sensor set follows model.sensors (14 or 5).
  Sim5dtGlove(Glove5dtModel model, GloveErrors errors, std::uint64_t seed);

  /// The report for the hand at this instant, or nullopt when the model
  /// drops it. raw = the 12-bit ADC count round(normalized · 4095) the
  /// model quantized to (0..4095); the decoder reads it as raw/4096, so
  /// within 1/4096 of the reading. `encoded`, when given, receives the values sent
  /// (raw and raw/4096), for checking a decoder against the model.
  std::optional<std::array<std::uint8_t, k5dtReportBytes>> report(const anat::HandAngles& hand,
                                                                  const anat::ArmAngles& arm,
                                                                  GloveSample* encoded = nullptr);

  const Glove5dtModel& model() const { return model_; }
  const GloveModel& sensor_model() const { return glove_; }

 private:
  Glove5dtModel model_;
  GloveModel glove_;
  GloveSample sample_;
};

}  // namespace demtrack::sim
