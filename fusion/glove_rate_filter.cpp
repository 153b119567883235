#include "fusion/glove_rate_filter.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <optional>

namespace demtrack::fusion {
namespace {

constexpr std::size_t kAngles = kHandAngleCount;
static_assert(sizeof(anat::HandAngles) == kAngles * sizeof(double), "HandAngles: doubles only");

using Values = std::array<double, kAngles>;

// HandAngles as the plain array of doubles it is (copied, not aliased).
Values values(const anat::HandAngles& h) {
  Values v{};
  std::memcpy(v.data(), &h, sizeof h);
  return v;
}
anat::HandAngles hand(const Values& v) {
  anat::HandAngles h;
  std::memcpy(static_cast<void*>(&h), v.data(), sizeof h);  // doubles only (static_assert above)
  return h;
}

// P ← F P Fᵀ + Q over dt (F = [1 dt; 0 1], white acceleration of density q).
AngleCovariance predict(const AngleCovariance& p, double dt, double q) {
  return {p.p00 + 2 * dt * p.p01 + dt * dt * p.p11 + q * dt * dt * dt / 3,
          p.p01 + dt * p.p11 + q * dt * dt / 2, p.p11 + q * dt};
}

// x at `to` from x at `from` along the model (θ + θ̇ dt, θ̇).
GloveState carried(const GloveState& s, std::int64_t to) {
  GloveState c = s;
  c.angle = advance(s, static_cast<double>(to - s.t_ns) * 1e-9);
  c.t_ns = to;
  return c;
}

}  // namespace

anat::HandAngles advance(const GloveState& s, double dt_s) {
  Values angle = values(s.angle);
  const Values rate = values(s.rate);
  for (std::size_t i = 0; i < kAngles; ++i) angle[i] += rate[i] * dt_s;
  return hand(angle);
}

GloveRateFilter::GloveRateFilter(GloveRateFilterParams params) : params_(params) {}

std::array<double, GloveRateFilter::kModels> GloveRateFilter::densities() const {
  return {params_.steady_accel_psd, params_.agile_accel_psd, params_.fast_accel_psd};
}

std::array<double, GloveRateFilter::kModels> GloveRateFilter::dwells() const {
  return {params_.steady_dwell_s, params_.agile_dwell_s, params_.fast_dwell_s};
}

// Inline: update() calls it three times per angle and report (a call
// each cost as much as its arithmetic); the arithmetic is the same.
inline GloveRateFilter::ModelEstimate GloveRateFilter::moment_matched(
    const std::array<ModelEstimate, kModels>& models, const std::array<double, kModels>& weight) {
  ModelEstimate x;
  for (std::size_t k = 0; k < kModels; ++k) {
    x.angle += weight[k] * models[k].angle;
    x.rate += weight[k] * models[k].rate;
  }
  for (std::size_t k = 0; k < kModels; ++k) {
    const double da = models[k].angle - x.angle, dr = models[k].rate - x.rate;
    x.p.p00 += weight[k] * (models[k].p.p00 + da * da);
    x.p.p01 += weight[k] * (models[k].p.p01 + da * dr);
    x.p.p11 += weight[k] * (models[k].p.p11 + dr * dr);
  }
  return x;
}

void GloveRateFilter::restart(std::int64_t t_ns, const anat::HandAngles& measured) {
  const double r = params_.angle_noise * params_.angle_noise;
  const AngleCovariance p0{r, 0, params_.initial_rate * params_.initial_rate};
  started_ = true;
  state_ = GloveState{};
  state_.t_ns = t_ns;
  state_.angle = measured;
  state_.restart = true;
  const Values z = values(measured);
  // Start with the models' long-run shares (their dwell times).
  const std::array<double, kModels> dwell = dwells();
  double dwell_sum = 0;
  for (const double d : dwell) dwell_sum += d;
  for (std::size_t i = 0; i < kAngles; ++i) {
    for (std::size_t k = 0; k < kModels; ++k) {
      models_[i].model[k] = {z[i], 0, p0};
      models_[i].weight[k] = dwell[k] / dwell_sum;
    }
    state_.covariance[i] = p0;
    state_.step_accel_psd[i] = params_.steady_accel_psd;
    state_.agile[i] = 1 - models_[i].weight[0];
  }
}

const GloveState& GloveRateFilter::update(std::int64_t t_ns, const anat::HandAngles& measured,
                                          const std::array<double, kHandAngleCount>* noise) {
  const std::int64_t gap = t_ns - state_.t_ns;
  if (!started_ || gap <= 0 || gap > params_.max_gap_ns) {
    restart(t_ns, measured);
    return state_;
  }
  const double dt = static_cast<double>(gap) * 1e-9;
  const std::array<double, kModels> q = densities();
  const std::array<double, kModels> dwell = dwells();
  // pi[i][j]: from model i to model j over dt (exponential dwell times).
  // The models form a ladder, steady ↔ agile ↔ fast: a finger speeds up
  // or settles through the middle one, so a still finger's noise does not
  // jump straight to the fast model (which would pass it as rate).
  std::array<std::array<double, kModels>, kModels> pi{};
  for (std::size_t i = 0; i < kModels; ++i) {
    const double stay = std::exp(-dt / dwell[i]);
    const bool middle = i > 0 && i + 1 < kModels;
    pi[i][i] = stay;
    if (i > 0) pi[i][i - 1] = middle ? (1 - stay) / 2 : 1 - stay;
    if (i + 1 < kModels) pi[i][i + 1] = middle ? (1 - stay) / 2 : 1 - stay;
  }
  Values angle{}, rate{};
  const Values z = values(measured);
  for (std::size_t i = 0; i < kAngles; ++i) {
    const double sigma = std::max(params_.angle_noise, noise ? (*noise)[i] : 0.0);
    const double r = sigma * sigma;
    AngleModels& m = models_[i];
    // Mixing: each model starts from the others' estimates weighted by
    // the probability that the finger came from them.
    std::array<ModelEstimate, kModels> mixed{};
    std::array<double, kModels> prior{};
    for (std::size_t j = 0; j < kModels; ++j) {
      for (std::size_t k = 0; k < kModels; ++k) prior[j] += pi[k][j] * m.weight[k];
      // No way into model j (its neighbours' weights underflowed): it
      // keeps its own estimate, at no weight.
      if (!(prior[j] > 0)) {
        mixed[j] = m.model[j];
        continue;
      }
      std::array<double, kModels> w{};
      for (std::size_t k = 0; k < kModels; ++k) w[k] = pi[k][j] * m.weight[k] / prior[j];
      mixed[j] = moment_matched(m.model, w);
    }
    // Each model predicts and takes the report; its likelihood re-weights it.
    std::array<double, kModels> posterior{};
    double total = 0;
    for (std::size_t j = 0; j < kModels; ++j) {
      const AngleCovariance a = predict(mixed[j].p, dt, q[j]);
      const double predicted = mixed[j].angle + dt * mixed[j].rate;
      const double innovation = z[i] - predicted;
      const double s = a.p00 + r;
      const double k0 = a.p00 / s, k1 = a.p01 / s;
      m.model[j] = {predicted + k0 * innovation,
                    mixed[j].rate + k1 * innovation,
                    {(1 - k0) * a.p00, (1 - k0) * a.p01, a.p11 - k1 * a.p01}};
      posterior[j] = prior[j] * std::exp(-0.5 * innovation * innovation / s) / std::sqrt(s);
      total += posterior[j];
    }
    // Every likelihood underflows only for a report far off all models:
    // the rate has changed abruptly.
    for (std::size_t j = 0; j < kModels; ++j)
      m.weight[j] = total > 0 ? posterior[j] / total : (j + 1 == kModels ? 1.0 : 0.0);
    // The combined (moment-matched) state.
    const ModelEstimate c = moment_matched(m.model, m.weight);
    angle[i] = c.angle;
    rate[i] = c.rate;
    state_.covariance[i] = c.p;
    double psd = 0;
    for (std::size_t j = 0; j < kModels; ++j) psd += m.weight[j] * q[j];
    state_.step_accel_psd[i] = psd;
    state_.agile[i] = 1 - m.weight[0];
  }
  state_.angle = hand(angle);
  state_.rate = hand(rate);
  state_.t_ns = t_ns;
  state_.restart = false;
  return state_;
}

std::optional<GloveState> GloveRateFilter::at(const std::deque<GloveState>& history,
                                              std::int64_t t_ns) const {
  if (history.empty() || t_ns < history.front().t_ns) return std::nullopt;
  if (t_ns >= history.back().t_ns) return carried(history.back(), t_ns);
  // The first state after t_ns; the one before it starts the interval.
  std::size_t k = history.size() - 1;
  while (k > 0 && history[k - 1].t_ns > t_ns) --k;
  const GloveState& before = history[k - 1];
  // RTS backwards from the newest state down to history[k]: x_s[j] =
  // x_f[j] + C_j (x_s[j+1] − F x_f[j]), C_j = P_f[j] Fᵀ P_p[j+1]⁻¹. A
  // restart at j+1 cuts the chain: nothing after it says anything of j.
  std::size_t end = history.size() - 1;
  for (std::size_t j = k; j < history.size(); ++j) {
    if (j > k && history[j].restart) {
      end = j - 1;
      break;
    }
  }
  if (history[k].restart) {
    // t_ns lies in a gap that restarted the filter: hold what came before.
    GloveState held = before;
    held.t_ns = t_ns;
    held.rate = anat::HandAngles{};
    return held;
  }
  Values angle = values(history[end].angle);
  Values rate = values(history[end].rate);
  // From a state at from_ns (covariances p_from) to the smoothed one at
  // to_ns, over a step of densities q (per angle).
  const auto smooth_step = [&](const GloveState& from, std::int64_t from_ns,
                               const std::array<AngleCovariance, kAngles>& p_from,
                               const std::array<double, kAngles>& q, std::int64_t to_ns) {
    const double dt = static_cast<double>(to_ns - from_ns) * 1e-9;
    const Values fa = values(from.angle);
    const Values fr = values(from.rate);
    for (std::size_t i = 0; i < kAngles; ++i) {
      const AngleCovariance& p = p_from[i];
      const AngleCovariance pp = predict(p, dt, q[i]);
      const double det = pp.p00 * pp.p11 - pp.p01 * pp.p01;
      // C = P Fᵀ Pp⁻¹, with P Fᵀ = [p00 + dt p01, p01; p01 + dt p11, p11].
      const double m00 = p.p00 + dt * p.p01, m01 = p.p01;
      const double m10 = p.p01 + dt * p.p11, m11 = p.p11;
      const double i00 = pp.p11 / det, i01 = -pp.p01 / det, i11 = pp.p00 / det;
      const double c00 = m00 * i00 + m01 * i01, c01 = m00 * i01 + m01 * i11;
      const double c10 = m10 * i00 + m11 * i01, c11 = m10 * i01 + m11 * i11;
      const double d0 = angle[i] - (fa[i] + dt * fr[i]);
      const double d1 = rate[i] - fr[i];
      angle[i] = fa[i] + c00 * d0 + c01 * d1;
      rate[i] = fr[i] + c10 * d0 + c11 * d1;
    }
  };
  for (std::size_t j = end; j > k; --j) {
    const GloveState& f = history[j - 1];
    smooth_step(f, f.t_ns, f.covariance, history[j].step_accel_psd, history[j].t_ns);
  }
  // Now (angle, rate) is the smoothed state at history[k]; t_ns lies in
  // [before, history[k]): the model's prediction from `before` to t_ns,
  // smoothed with it.
  const double dt = static_cast<double>(t_ns - before.t_ns) * 1e-9;
  std::array<AngleCovariance, kAngles> p_t{};
  for (std::size_t i = 0; i < kAngles; ++i)
    p_t[i] = predict(before.covariance[i], dt, history[k].step_accel_psd[i]);
  const GloveState at_t = carried(before, t_ns);
  smooth_step(at_t, t_ns, p_t, history[k].step_accel_psd, history[k].t_ns);
  GloveState out = at_t;
  out.angle = hand(angle);
  out.rate = hand(rate);
  return out;
}

}  // namespace demtrack::fusion
