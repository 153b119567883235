#include "fusion/glove_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <sstream>
#include <type_traits>

namespace demtrack::fusion {
namespace {

using S = GloveSensor;
constexpr double kDipPerPip = 2.0 / 3.0;  // tendon coupling of DIP to PIP
constexpr double kPipPerMcp = 1.0;        // grasp synergy, for gloves with no PIP sensor
constexpr double kCmcPerThumbMcp =
    1.2;  // thumb CMC flexion synergy, for gloves with no palm sensor

bool is_abduction(S s) {
  return s == S::thumb_index || s == S::index_middle || s == S::middle_ring || s == S::ring_little;
}
bool is_flex(S s) {
  return static_cast<int>(s) <= static_cast<int>(S::little_far) && !is_abduction(s);
}

constexpr std::size_t idx(S s) { return static_cast<std::size_t>(s); }

}  // namespace

anat::HandAngles reference_hand(HandCalibrationPose pose) {
  anat::HandAngles h;
  switch (pose) {
    case HandCalibrationPose::open:
      h.thumb = {0.0, 0.4, 0.0, 0.0};
      for (std::size_t f = 0; f < 4; ++f)
        h.fingers[f] = {0.0, 0.05, 0.05 * kDipPerPip, 0.06 * (1.5 - static_cast<double>(f))};
      break;
    case HandCalibrationPose::grip:  // around a 4 cm cylinder
      h.thumb = {0.5, 0.5, 0.4, 0.3};
      for (auto& f : h.fingers) f = {1.0, 1.2, 1.2 * kDipPerPip, 0.0};
      break;
    case HandCalibrationPose::fist:
      h.thumb = {0.7, 0.1, 0.6, 0.5};
      for (auto& f : h.fingers) f = {1.35, 1.6, 1.6 * kDipPerPip, 0.0};
      break;
    case HandCalibrationPose::spread:
      h.thumb = {0.0, 0.8, 0.0, 0.0};
      for (std::size_t f = 0; f < 4; ++f)
        h.fingers[f] = {0.0, 0.05, 0.05 * kDipPerPip, 0.2 * (1.5 - static_cast<double>(f))};
      break;
  }
  return h;
}

std::string_view to_string(HandCalibrationPose pose) {
  switch (pose) {
    case HandCalibrationPose::open: return "open";
    case HandCalibrationPose::grip: return "grip";
    case HandCalibrationPose::fist: return "fist";
    case HandCalibrationPose::spread: return "spread";
  }
  return "unknown";
}

std::optional<double> sensor_angle(S sensor, const anat::HandAngles& h,
                                   const anat::ArmAngles& arm) {
  const auto& f = h.fingers;
  switch (sensor) {
    case S::thumb_near: return h.thumb.mcp_flexion;
    case S::thumb_far: return h.thumb.ip_flexion;
    case S::thumb_index: return h.thumb.cmc_abduction;
    case S::index_near: return f[0].mcp_flexion;
    case S::index_far: return f[0].pip_flexion;
    case S::index_middle: return f[0].spread - f[1].spread;
    case S::middle_near: return f[1].mcp_flexion;
    case S::middle_far: return f[1].pip_flexion;
    case S::middle_ring: return f[1].spread - f[2].spread;
    case S::ring_near: return f[2].mcp_flexion;
    case S::ring_far: return f[2].pip_flexion;
    case S::ring_little: return f[2].spread - f[3].spread;
    case S::little_near: return f[3].mcp_flexion;
    case S::little_far: return f[3].pip_flexion;
    case S::thumb_palm: return h.thumb.cmc_flexion;
    case S::wrist_bend: return arm.wrist_flexion;
    case S::wrist_pitch:
    case S::wrist_roll: return std::nullopt;
  }
  return std::nullopt;
}

GloveSensor glove_neighbour(S s) {
  switch (s) {
    case S::thumb_near: return S::thumb_index;
    case S::thumb_far: return S::thumb_near;
    case S::thumb_index: return S::index_near;
    case S::index_near: return S::index_middle;
    case S::index_far: return S::index_near;
    case S::index_middle: return S::middle_near;
    case S::middle_near: return S::middle_ring;
    case S::middle_far: return S::middle_near;
    case S::middle_ring: return S::ring_near;
    case S::ring_near: return S::ring_little;
    case S::ring_far: return S::ring_near;
    case S::ring_little: return S::little_near;
    case S::little_near: return S::ring_little;
    case S::little_far: return S::little_near;
    default: return s;
  }
}

SensorSpan nominal_span(S s) {
  if (is_abduction(s)) return {-0.2, 0.9};
  if (s == S::thumb_palm) return {-0.2, 1.2};
  if (s == S::wrist_bend) return {-1.2, 1.2};
  return {-0.1, 1.8};
}

GloveCalibration::GloveCalibration() {
  for (std::size_t i = 0; i < kGloveSensorCount; ++i) {
    const SensorSpan span = nominal_span(static_cast<S>(i));
    curves_[i] = {{0.0, span.at_zero}, {1.0, span.at_full}};
  }
}

void GloveCalibration::capture(HandCalibrationPose pose, const GloveSample& mean_sample) {
  captured_[static_cast<std::size_t>(pose)] = mean_sample;
}

namespace {

// A pose's mean reading this close to the converter's top (4095 of 4096
// counts for 12 bits) was clipped for at least part of the hold: the
// bend sensor read more than the converter holds, so the pose's angle
// lies beyond the reading. 16 counts, a few times a bend sensor's noise.
// (The bottom is not treated so: an open hand read at 0 is still the
// open hand, and the hand rests there most.)
constexpr double kClippedAbove = 1.0 - 17.0 / 4096.0;
// The most bend (rad, ≈ 14°) a clipped pose's knot may leave unread at
// the rail when it is left out of the curve. (Chosen on the scripted
// hands of fourteen simulation seeds and nine sessions, against the
// standard station's finger test: 0.4 rad read a ring finger's fist
// 19° short there, 6.6° RMSE; 0.25–0.3 gave the broad set's best rates
// and angles.)
constexpr double kLargestUnreadBend = 0.25;

}  // namespace

std::optional<std::string> GloveCalibration::fit() {
  const auto& open = captured_[static_cast<std::size_t>(HandCalibrationPose::open)];
  const auto& fist = captured_[static_cast<std::size_t>(HandCalibrationPose::fist)];
  if (!open || !fist)
    return std::string("glove calibration needs at least the open and fist poses");
  GloveCalibration fitted;
  fitted.captured_ = captured_;
  for (std::size_t i = 0; i < kGloveSensorCount; ++i) {
    const auto sensor = static_cast<S>(i);
    if (!open->has(sensor) || !sensor_angle(sensor, {})) continue;
    // Knots from the poses that move this sensor's own angle; the other
    // poses are kept for the coupling fit.
    std::vector<HandCalibrationPose> poses;
    if (is_abduction(sensor)) {
      poses = {HandCalibrationPose::open, HandCalibrationPose::spread};
    } else {
      poses = {HandCalibrationPose::open, HandCalibrationPose::grip, HandCalibrationPose::fist};
    }
    std::vector<std::pair<double, double>> knots, clipped;
    for (const auto pose : poses) {
      const auto& c = captured_[static_cast<std::size_t>(pose)];
      if (!c || !c->has(sensor)) continue;
      (c->normalized[i] < kClippedAbove ? knots : clipped)
          .emplace_back(c->normalized[i], *sensor_angle(sensor, reference_hand(pose)));
    }
    // A clipped pose's knot squeezes the curve below it: every angle
    // between the last unclipped pose and the rail reads as too little
    // bend, and its rate with it. Without it the unclipped poses' curve,
    // run on to the rail, reads that stretch right, and the rail itself
    // as the curve's end, short of the clipped pose's angle. So the knot
    // is left out where that shortfall is small; where it is large (the
    // grip already near the rail), a fist read at the rail is better read
    // as the fist, and the knot stays. With fewer than two unclipped
    // poses the clipped knots stay too (a squeezed curve is better than
    // none).
    if (knots.size() >= 2) {
      std::sort(knots.begin(), knots.end());
      const std::vector<std::pair<double, double>> unclipped = knots;
      for (const auto& k : clipped) {
        if (k.second - map(unclipped, k.first).angle > kLargestUnreadBend) knots.push_back(k);
      }
    } else {
      knots.insert(knots.end(), clipped.begin(), clipped.end());
    }
    std::sort(knots.begin(), knots.end());
    // Keep a strictly increasing curve: drop knots that would fold it.
    std::vector<std::pair<double, double>> mono;
    for (const auto& k : knots) {
      if (mono.empty() || (k.first > mono.back().first + 1e-6 && k.second > mono.back().second))
        mono.push_back(k);
    }
    if (mono.size() >= 2) fitted.curves_[i] = mono;
  }
  // Coupling: a pose that moves the neighbour but not this sensor's own
  // angle shows how much of the neighbour leaks in.
  for (std::size_t i = 0; i < kGloveSensorCount; ++i) {
    const auto sensor = static_cast<S>(i);
    const S other = glove_neighbour(sensor);
    if (other == sensor || !open->has(sensor) || !open->has(other)) continue;
    const HandCalibrationPose probe =
        is_abduction(sensor) ? HandCalibrationPose::fist : HandCalibrationPose::spread;
    const auto& c = captured_[static_cast<std::size_t>(probe)];
    if (!c) continue;
    const double own_ref = *sensor_angle(sensor, reference_hand(probe)) -
                           *sensor_angle(sensor, reference_hand(HandCalibrationPose::open));
    const double other_ref = *sensor_angle(other, reference_hand(probe)) -
                             *sensor_angle(other, reference_hand(HandCalibrationPose::open));
    if (std::abs(other_ref) < 0.1 || (is_flex(sensor) && is_flex(other))) continue;
    const double own_measured =
        fitted.map(sensor, c->normalized[i]).angle - fitted.map(sensor, open->normalized[i]).angle;
    fitted.coupling_[i] = (own_measured - own_ref) / other_ref;
  }
  fitted.calibrated_ = true;
  *this = std::move(fitted);
  return std::nullopt;
}

GloveCalibration::CurvePoint GloveCalibration::map(const std::vector<std::pair<double, double>>& k,
                                                   double v) {
  if (k.size() == 3) {
    // Three knots (open, grip, fist): the parabola through them. A bend
    // sensor's response is smooth, so between the poses it bends like the
    // parabola, not with a kink at the middle knot (a kink is a jump in
    // the gain, and so in the finger's rate). Outside, the end slopes; a
    // parabola that would fold between the end knots is not used.
    const double x0 = k[0].first, x1 = k[1].first, x2 = k[2].first;
    const double s01 = (k[1].second - k[0].second) / (x1 - x0);
    const double s12 = (k[2].second - k[1].second) / (x2 - x1);
    const double c = (s12 - s01) / (x2 - x0);  // a + b (x − x0) + c (x − x0)(x − x1)
    const double slope0 = s01 + c * (x0 - x1), slope2 = s01 + c * (2 * x2 - x0 - x1);
    if (slope0 > 0 && slope2 > 0) {
      if (v <= x0) return {k[0].second + slope0 * (v - x0), slope0};
      if (v >= x2) return {k[2].second + slope2 * (v - x2), slope2};
      return {k[0].second + s01 * (v - x0) + c * (v - x0) * (v - x1),
              s01 + c * ((v - x0) + (v - x1))};
    }
  }
  // Piecewise linear, end slopes extrapolated.
  std::size_t i = 1;
  while (i + 1 < k.size() && v > k[i].first) ++i;
  const auto& a = k[i - 1];
  const auto& b = k[i];
  return {a.second + (b.second - a.second) * (v - a.first) / (b.first - a.first),
          (b.second - a.second) / (b.first - a.first)};
}

namespace {

// HandAngles seen as kAngles doubles in declaration order (the order
// angle_noise() reports): the thumb's four angles, then each finger's.
constexpr std::size_t kAngles = sizeof(anat::HandAngles) / sizeof(double);
using AngleValues = std::array<double, kAngles>;
constexpr std::size_t kThumbCmcFlexion = 0, kThumbCmcAbduction = 1, kThumbMcp = 2, kThumbIp = 3;
constexpr std::size_t mcp(std::size_t finger) { return 4 + 4 * finger; }
constexpr std::size_t pip(std::size_t finger) { return mcp(finger) + 1; }
constexpr std::size_t dip(std::size_t finger) { return mcp(finger) + 2; }
constexpr std::size_t spread(std::size_t finger) { return mcp(finger) + 3; }
static_assert(sizeof(anat::HandAngles) == kAngles * sizeof(double), "HandAngles: doubles only");
static_assert(offsetof(anat::HandAngles, thumb) == 0 &&
              offsetof(anat::ThumbAngles, cmc_flexion) == kThumbCmcFlexion * sizeof(double) &&
              offsetof(anat::ThumbAngles, cmc_abduction) == kThumbCmcAbduction * sizeof(double) &&
              offsetof(anat::ThumbAngles, mcp_flexion) == kThumbMcp * sizeof(double) &&
              offsetof(anat::ThumbAngles, ip_flexion) == kThumbIp * sizeof(double));
static_assert(offsetof(anat::HandAngles, fingers) == mcp(0) * sizeof(double) &&
              sizeof(anat::FingerAngles) == 4 * sizeof(double) &&
              offsetof(anat::FingerAngles, pip_flexion) == (pip(0) - mcp(0)) * sizeof(double) &&
              offsetof(anat::FingerAngles, dip_flexion) == (dip(0) - mcp(0)) * sizeof(double) &&
              offsetof(anat::FingerAngles, spread) == (spread(0) - mcp(0)) * sizeof(double));

// The sensors a hand angle comes from (the wrist's feed none).
constexpr std::size_t kHandSensors = idx(S::thumb_palm) + 1;

// A value with its derivative by each hand sensor's normalized reading
// that moves it: angle_noise() carries these through the very assembly
// angles() runs on plain values, so the gains follow the curves and the
// coupling exactly (one pass, where a numeric difference evaluates the
// mapping twice per sensor). Sparse, sensors ascending: an angle depends
// on at most four sensors (a spread: two abduction sensors and the flex
// sensors coupled into them), so a sample's gains cost a few dozen
// products, not a dense 20 × 15 Jacobian. The gains and their sums are
// those of the dense products bit for bit (the terms left out are zeros).
struct Sensitive {
  static constexpr std::size_t kMostSensors = 8;  // twice what the assembly needs
  double value = 0;
  std::size_t count = 0;
  std::array<std::uint8_t, kMostSensors> sensor{};
  std::array<double, kMostSensors> gain{};

  Sensitive() = default;
  // A constant (a reference angle): no sensor moves it.
  Sensitive(double constant) : value(constant) {}
};

// a + b or a − b, the gains of sensors in both summed.
Sensitive combine(const Sensitive& a, const Sensitive& b, bool subtract) {
  Sensitive r(subtract ? a.value - b.value : a.value + b.value);
  std::size_t i = 0, j = 0;
  while ((i < a.count || j < b.count) && r.count < Sensitive::kMostSensors) {
    const bool from_a = j >= b.count || (i < a.count && a.sensor[i] <= b.sensor[j]);
    const bool from_b = i >= a.count || (j < b.count && b.sensor[j] <= a.sensor[i]);
    double g = 0;
    if (from_a && from_b) {
      g = subtract ? a.gain[i] - b.gain[j] : a.gain[i] + b.gain[j];
    } else if (from_a) {
      g = a.gain[i];
    } else {
      g = subtract ? -b.gain[j] : b.gain[j];
    }
    r.sensor[r.count] = from_a ? a.sensor[i] : b.sensor[j];
    r.gain[r.count++] = g;
    i += from_a ? 1 : 0;
    j += from_b ? 1 : 0;
  }
  return r;
}
Sensitive operator+(const Sensitive& a, const Sensitive& b) { return combine(a, b, false); }
Sensitive operator-(const Sensitive& a, const Sensitive& b) { return combine(a, b, true); }
Sensitive operator*(double k, Sensitive a) {
  a.value = k * a.value;
  for (std::size_t i = 0; i < a.count; ++i) a.gain[i] *= k;
  return a;
}
Sensitive operator*(Sensitive a, double k) {
  a.value = a.value * k;
  for (std::size_t i = 0; i < a.count; ++i) a.gain[i] *= k;
  return a;
}

const AngleValues& open_hand_values() {
  static const AngleValues open = [] {
    AngleValues v{};
    const anat::HandAngles h = reference_hand(HandCalibrationPose::open);
    std::memcpy(v.data(), &h, sizeof h);
    return v;
  }();
  return open;
}

// The hand angles from the curves' values of the present hand sensors
// (`raw`, nullopt where absent) and the cross-coupling coefficients.
// Value is double for angles() and Sensitive for angle_noise(); the value
// part is the same arithmetic either way.
template <class Value>
std::array<Value, kAngles> assemble(const std::array<std::optional<Value>, kHandSensors>& raw,
                                    const std::array<double, kGloveSensorCount>& coupling) {
  auto value = [&](S sensor) -> std::optional<Value> {
    const std::size_t i = idx(sensor);
    if (!raw[i]) return std::nullopt;
    Value v = *raw[i];
    const S other = glove_neighbour(sensor);
    if (coupling[i] != 0 && raw[idx(other)]) v = v - coupling[i] * *raw[idx(other)];
    return v;
  };

  std::array<Value, kAngles> h{};
  const AngleValues& open = open_hand_values();
  for (std::size_t k = 0; k < kAngles; ++k) h[k] = open[k];
  const std::array<std::array<S, 2>, 4> fingers = {{{S::index_near, S::index_far},
                                                    {S::middle_near, S::middle_far},
                                                    {S::ring_near, S::ring_far},
                                                    {S::little_near, S::little_far}}};
  for (std::size_t f = 0; f < 4; ++f) {
    if (auto m = value(fingers[f][0])) {
      h[pip(f)] = *m * kPipPerMcp;
      h[mcp(f)] = std::move(*m);
    }
    if (auto p = value(fingers[f][1])) h[pip(f)] = std::move(*p);
    h[dip(f)] = h[pip(f)] * kDipPerPip;
  }
  // Abduction sensors measure spread differences only. A hand fans out
  // about the gap between middle and ring finger, so the middle finger sits
  // half that gap towards the thumb; the others chain outwards from it.
  const auto im = value(S::index_middle), mr = value(S::middle_ring), rl = value(S::ring_little);
  if (im || mr || rl) {
    const Value gap = mr.value_or(0.06);
    h[spread(1)] = 0.5 * gap;
    h[spread(0)] = h[spread(1)] + im.value_or(0.06);
    h[spread(2)] = h[spread(1)] - gap;
    h[spread(3)] = h[spread(2)] - rl.value_or(0.06);
  }
  if (auto m = value(S::thumb_near)) {
    h[kThumbCmcFlexion] = *m * kCmcPerThumbMcp;
    h[kThumbMcp] = std::move(*m);
  }
  if (auto ip = value(S::thumb_far)) h[kThumbIp] = std::move(*ip);
  if (auto abd = value(S::thumb_index)) h[kThumbCmcAbduction] = std::move(*abd);
  if (auto palm = value(S::thumb_palm)) h[kThumbCmcFlexion] = std::move(*palm);
  return h;
}

bool usable(const GloveSample& s, std::size_t i) {
  return s.present.test(i) && std::isfinite(s.normalized[i]);
}

}  // namespace

anat::HandAngles GloveCalibration::angles(const GloveSample& s) const {
  std::array<std::optional<double>, kHandSensors> raw;
  for (std::size_t i = 0; i < kHandSensors; ++i) {
    if (usable(s, i)) raw[i] = map(static_cast<S>(i), s.normalized[i]).angle;
  }
  const AngleValues v = assemble(raw, coupling_);
  anat::HandAngles h;
  static_assert(std::is_trivially_copyable_v<anat::HandAngles>);
  std::memcpy(static_cast<void*>(&h), v.data(), sizeof h);
  return h;
}

anat::HandAngles GloveCalibration::angles(const GloveSample& s, double sensor_noise,
                                          AngleNoise& noise) const {
  // Each angle's gain by each sensor: the curve's slope at the reading,
  // carried through the coupling and the assembly.
  std::array<std::optional<Sensitive>, kHandSensors> raw;
  for (std::size_t i = 0; i < kHandSensors; ++i) {
    if (!usable(s, i)) continue;
    const CurvePoint p = map(static_cast<S>(i), s.normalized[i]);
    Sensitive& r = raw[i].emplace(p.angle);
    r.count = 1;
    r.sensor[0] = static_cast<std::uint8_t>(i);
    r.gain[0] = p.slope;
  }
  const std::array<Sensitive, kAngles> h = assemble(raw, coupling_);
  AngleValues v{};
  for (std::size_t k = 0; k < kAngles; ++k) {
    v[k] = h[k].value;
    // Independent sensors: the variances add.
    double variance = 0;
    for (std::size_t i = 0; i < h[k].count; ++i) variance += h[k].gain[i] * h[k].gain[i];
    noise[k] = std::sqrt(variance) * sensor_noise;
  }
  anat::HandAngles angles;
  std::memcpy(static_cast<void*>(&angles), v.data(), sizeof angles);
  return angles;
}

GloveCalibration::AngleNoise GloveCalibration::angle_noise(const GloveSample& s,
                                                           double sensor_noise) const {
  AngleNoise noise{};
  (void)angles(s, sensor_noise, noise);
  return noise;
}

std::string GloveCalibration::serialize() const {
  std::ostringstream out;
  out.precision(17);
  for (std::size_t i = 0; i < kGloveSensorCount; ++i) {
    out << to_string(static_cast<S>(i)) << " coupling=" << coupling_[i];
    for (const auto& [v, a] : curves_[i]) out << ' ' << v << ':' << a;
    out << '\n';
  }
  return out.str();
}

std::optional<GloveCalibration> GloveCalibration::parse(const std::string& text,
                                                        std::string* error) {
  GloveCalibration c;
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  auto fail = [&](const std::string& why) -> std::optional<GloveCalibration> {
    if (error) *error = "glove calibration line " + std::to_string(line_no) + ": " + why;
    return std::nullopt;
  };
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::istringstream fields(line);
    std::string name, coupling;
    fields >> name >> coupling;
    std::optional<std::size_t> sensor;
    for (std::size_t i = 0; i < kGloveSensorCount; ++i) {
      if (to_string(static_cast<S>(i)) == name) sensor = i;
    }
    if (!sensor) return fail("unknown sensor '" + name + "'");
    if (coupling.rfind("coupling=", 0) != 0) return fail("expected coupling=<value>");
    try {
      c.coupling_[*sensor] = std::stod(coupling.substr(9));
    } catch (...) {
      return fail("coupling is not a number");
    }
    std::vector<std::pair<double, double>> knots;
    std::string knot;
    while (fields >> knot) {
      const auto colon = knot.find(':');
      if (colon == std::string::npos) return fail("knot '" + knot + "' is not value:angle");
      try {
        knots.emplace_back(std::stod(knot.substr(0, colon)), std::stod(knot.substr(colon + 1)));
      } catch (...) {
        return fail("knot '" + knot + "' is not value:angle");
      }
      if (!std::isfinite(knots.back().first) || !std::isfinite(knots.back().second)) {
        return fail("knot '" + knot + "' is not finite");
      }
      if (knots.size() > 1 && knots.back().first <= knots[knots.size() - 2].first) {
        return fail("knots of '" + name + "' do not increase");
      }
    }
    if (knots.size() < 2) return fail("'" + name + "' needs at least two knots");
    c.curves_[*sensor] = knots;
  }
  c.calibrated_ = true;
  return c;
}

}  // namespace demtrack::fusion
