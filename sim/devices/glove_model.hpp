// A bend-sensor data glove on a simulated hand: each sensor reads one
// anatomical angle (or the difference of two, for abduction sensors)
// through the imperfections real flex sensors have — a non-linear
// response, hysteresis, cross-talk from the neighbouring sensor, noise,
// ADC quantization — with per-glove variation of gain and offset.
// Deterministic for a seed. What each sensor measures and which sensor
// couples into which are the glove facts in fusion/glove_calibration.hpp.
#pragma once

#include <array>
#include <cstdint>
#include <optional>

#include "fusion/anatomy.hpp"
#include "fusion/glove_calibration.hpp"
#include "fusion/samples.hpp"
#include "sim/motion/rng.hpp"

namespace demtrack::sim {

struct GloveErrors {
  double rate_hz = 75;          ///< report rate
  double gain_spread = 0.15;    ///< per-sensor gain variation, fraction (1σ)
  double offset_spread = 0.05;  ///< per-sensor offset, fraction of full scale (1σ)
  double nonlinearity = 0.15;   ///< quadratic term of the response, fraction of full scale
  double hysteresis = 0.01;     ///< dead band, fraction of full scale
  double cross_talk = 0.06;     ///< fraction of the neighbour's angle that leaks in
  double noise = 0.002;         ///< fraction of full scale (1σ)
  int adc_bits = 12;
  double dropout = 0.001;
};

class GloveModel {
 public:
  /// `sensors`: which sensors the glove has (5DT 5- or 14-sensor sets).
  GloveModel(std::bitset<kGloveSensorCount> sensors, GloveErrors errors, std::uint64_t seed);

  /// Normalized outputs in [0, 1] (before quantization to the protocol's
  /// raw counts); sensors the glove lacks are left 0 and not present.
  /// Returns nullopt when this report is dropped.
  std::optional<std::array<double, kGloveSensorCount>> read(const anat::HandAngles& hand,
                                                            const anat::ArmAngles& arm);

  const std::bitset<kGloveSensorCount>& sensors() const { return sensors_; }
  const GloveErrors& errors() const { return errors_; }

 private:
  std::bitset<kGloveSensorCount> sensors_;
  GloveErrors errors_;
  Rng rng_;
  std::array<double, kGloveSensorCount> gain_{}, offset_{}, held_{};
  std::array<bool, kGloveSensorCount> primed_{};
};

/// The 5DT 14-sensor set (sensors 0..13) and 5-sensor set (the "near" ones).
std::bitset<kGloveSensorCount> glove_5dt_14_sensors();
std::bitset<kGloveSensorCount> glove_5dt_5_sensors();

}  // namespace demtrack::sim
