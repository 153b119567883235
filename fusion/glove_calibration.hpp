// From a data glove's normalized sensor values to hand joint angles.
//
// Per sensor a monotone response curve through points captured in known
// hand poses (open hand, a cylinder grip, fist, and spread): through the
// three flexion poses the parabola (a bend sensor's response is smooth: no
// kink, so no jump in the gain at the grip pose), else piecewise linear,
// extrapolated with the end slopes — so a bend sensor's non-linear
// response is followed, not just its min/max. Then a
// cross-coupling correction between neighbouring flex and abduction
// sensors (the coefficients come from poses that move one and not the
// other), DIP from PIP where the glove has no DIP sensor (DIP ≈ ⅔ PIP, the
// tendon coupling of the fingers), and the thumb's opposition from its
// abduction and palm (roll) sensors.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "fusion/anatomy.hpp"
#include "fusion/samples.hpp"

namespace demtrack::fusion {

/// The reference poses a trainee is asked to hold, with the angles the
/// calibration assumes for them (rad).
enum class HandCalibrationPose : std::uint8_t { open = 0, grip, fist, spread };
inline constexpr std::size_t kHandCalibrationPoseCount = 4;
anat::HandAngles reference_hand(HandCalibrationPose pose);
std::string_view to_string(HandCalibrationPose pose);

class GloveCalibration {
 public:
  /// Uncalibrated: every sensor maps [0, 1] linearly onto its nominal
  /// anatomical range.
  GloveCalibration();

  /// Records the mean normalized values observed while the trainee held
  /// `pose` (sensors not present are ignored).
  void capture(HandCalibrationPose pose, const GloveSample& mean_sample);
  /// Fits the curves and coupling from the captured poses. Needs at least
  /// open and fist; returns a message naming what is missing otherwise.
  std::optional<std::string> fit();
  bool calibrated() const { return calibrated_; }
  /// Whether `other` maps every sample to the same angles (same curves
  /// and coupling; the captured poses do not matter).
  bool maps_like(const GloveCalibration& other) const {
    return curves_ == other.curves_ && coupling_ == other.coupling_;
  }

  /// Joint angles from one sample. Sensors the glove lacks leave the
  /// corresponding angles at the open-hand reference (or coupled values).
  anat::HandAngles angles(const GloveSample& s) const;

  /// Per joint angle (in HandAngles' order, rad) the 1σ error that a
  /// normalized noise of `sensor_noise` (1σ, each present sensor alike and
  /// independent) makes in angles(s): the noise through the curves' local
  /// gain and the coupling. Where a curve is steep (two poses' readings
  /// close together, e.g. near the converter's limit) a count of noise is
  /// a degree, and the rate filter must trust that angle less. The gains
  /// are analytic (each curve's slope at the reading through the coupling
  /// and the assembly of angles()), one pass per sample.
  using AngleNoise = std::array<double, sizeof(anat::HandAngles) / sizeof(double)>;
  AngleNoise angle_noise(const GloveSample& s, double sensor_noise) const;
  /// angles(s) and angle_noise(s, sensor_noise) from the one pass (the
  /// angles bit for bit those of angles(s)).
  anat::HandAngles angles(const GloveSample& s, double sensor_noise, AngleNoise& noise) const;

  /// The curve of one sensor: (normalized value, angle rad) knots.
  const std::vector<std::pair<double, double>>& curve(GloveSensor s) const {
    return curves_[static_cast<std::size_t>(s)];
  }
  /// Persisted form: one line per sensor, "sensor k1:v1,a1 ...", and the
  /// coupling coefficients; parse() reads what serialize() wrote.
  std::string serialize() const;
  static std::optional<GloveCalibration> parse(const std::string& text, std::string* error);

 private:
  /// A curve at one normalized reading: the angle (rad) and its slope
  /// there (rad per unit of normalized reading).
  struct CurvePoint {
    double angle;
    double slope;
  };
  CurvePoint map(GloveSensor s, double normalized) const {
    return map(curves_[static_cast<std::size_t>(s)], normalized);
  }
  /// The same on a curve's knots (sorted, at least two).
  static CurvePoint map(const std::vector<std::pair<double, double>>& knots, double normalized);

  std::array<std::vector<std::pair<double, double>>, kGloveSensorCount> curves_;
  std::array<std::optional<GloveSample>, kHandCalibrationPoseCount> captured_;
  /// Flex sensor ← its abduction neighbour, and abduction ← flex neighbour (rad/rad).
  std::array<double, kGloveSensorCount> coupling_{};
  bool calibrated_ = false;
};

/// The anatomical angle (rad) a glove sensor measures: flexion of one
/// joint, the difference of two fingers' spread for abduction sensors,
/// wrist flexion for the wrist bend sensor; nullopt for the tilt sensors.
std::optional<double> sensor_angle(GloveSensor sensor, const anat::HandAngles& hand,
                                   const anat::ArmAngles& arm = {});

/// The sensor physically next to `s` on a bend-sensor glove, whose bending
/// couples into it (flex ↔ the abduction sensor beside it); `s` if none.
GloveSensor glove_neighbour(GloveSensor s);

/// The nominal anatomical range a sensor spans (rad): the uncalibrated map
/// sends normalized 0 to `at_zero` and 1 to `at_full`.
struct SensorSpan {
  double at_zero;
  double at_full;
};
SensorSpan nominal_span(GloveSensor s);

}  // namespace demtrack::fusion
