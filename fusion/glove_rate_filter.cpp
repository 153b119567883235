#include "fusion/glove_rate_filter.hpp"

#include <array>
#include <cstring>
#include <optional>

namespace demtrack::fusion {
namespace {

constexpr std::size_t kAngles = sizeof(anat::HandAngles) / sizeof(double);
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

// A symmetric 2×2 covariance of (θ, θ̇).
struct Cov {
  double a00, a01, a11;
};

// P ← F P Fᵀ + Q over dt (F = [1 dt; 0 1], white acceleration of density q).
Cov predict(const Cov& p, double dt, double q) {
  return {p.a00 + 2 * dt * p.a01 + dt * dt * p.a11 + q * dt * dt * dt / 3,
          p.a01 + dt * p.a11 + q * dt * dt / 2, p.a11 + q * dt};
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

const GloveState& GloveRateFilter::update(std::int64_t t_ns, const anat::HandAngles& measured) {
  const double r = params_.angle_noise * params_.angle_noise;
  const std::int64_t gap = t_ns - state_.t_ns;
  if (!started_ || gap <= 0 || gap > params_.max_gap_ns) {
    started_ = true;
    state_ = GloveState{};
    state_.t_ns = t_ns;
    state_.angle = measured;
    state_.p00 = r;
    state_.p11 = params_.initial_rate * params_.initial_rate;
    state_.restart = true;
    return state_;
  }
  const double dt = static_cast<double>(gap) * 1e-9;
  const Cov a = predict({state_.p00, state_.p01, state_.p11}, dt, params_.accel_psd);
  // Update with θ: gain k = P Hᵀ / (H P Hᵀ + r), H = [1 0].
  const double s = a.a00 + r;
  const double k0 = a.a00 / s;
  const double k1 = a.a01 / s;
  state_.p00 = (1 - k0) * a.a00;
  state_.p01 = (1 - k0) * a.a01;
  state_.p11 = a.a11 - k1 * a.a01;
  Values angle = values(state_.angle);
  Values rate = values(state_.rate);
  const Values z = values(measured);
  for (std::size_t i = 0; i < kAngles; ++i) {
    const double predicted = angle[i] + dt * rate[i];
    const double innovation = z[i] - predicted;
    angle[i] = predicted + k0 * innovation;
    rate[i] += k1 * innovation;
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
  const auto smooth_step = [&](const GloveState& from, std::int64_t from_ns, const Cov& p_from,
                               std::int64_t to_ns) {
    // From a state at from_ns (covariance p_from) to the smoothed one at to_ns.
    const double dt = static_cast<double>(to_ns - from_ns) * 1e-9;
    const Cov pp = predict(p_from, dt, params_.accel_psd);
    const double det = pp.a00 * pp.a11 - pp.a01 * pp.a01;
    // C = P Fᵀ Pp⁻¹, with P Fᵀ = [a00 + dt a01, a01; a01 + dt a11, a11].
    const double m00 = p_from.a00 + dt * p_from.a01, m01 = p_from.a01;
    const double m10 = p_from.a01 + dt * p_from.a11, m11 = p_from.a11;
    const double i00 = pp.a11 / det, i01 = -pp.a01 / det, i11 = pp.a00 / det;
    const double c00 = m00 * i00 + m01 * i01, c01 = m00 * i01 + m01 * i11;
    const double c10 = m10 * i00 + m11 * i01, c11 = m10 * i01 + m11 * i11;
    const Values fa = values(from.angle);
    const Values fr = values(from.rate);
    for (std::size_t i = 0; i < kAngles; ++i) {
      const double d0 = angle[i] - (fa[i] + dt * fr[i]);
      const double d1 = rate[i] - fr[i];
      angle[i] = fa[i] + c00 * d0 + c01 * d1;
      rate[i] = fr[i] + c10 * d0 + c11 * d1;
    }
  };
  for (std::size_t j = end; j > k; --j) {
    const GloveState& f = history[j - 1];
    smooth_step(f, f.t_ns, {f.p00, f.p01, f.p11}, history[j].t_ns);
  }
  // Now (angle, rate) is the smoothed state at history[k]; t_ns lies in
  // [before, history[k]): the model's prediction from `before` to t_ns,
  // smoothed with it.
  const double dt = static_cast<double>(t_ns - before.t_ns) * 1e-9;
  const Cov p_t = predict({before.p00, before.p01, before.p11}, dt, params_.accel_psd);
  const GloveState at_t = carried(before, t_ns);
  smooth_step(at_t, t_ns, p_t, history[k].t_ns);
  GloveState out = at_t;
  out.angle = hand(angle);
  out.rate = hand(rate);
  return out;
}

}  // namespace demtrack::fusion
