#include "fusion/orientation_mag_calibration.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

#include "fusion/least_median.hpp"

namespace demtrack::fusion {
namespace {

struct Pass {
  Eigen::Vector3d offset;
  double radius = 0;
  double sigma = 0;  // worst-direction standard error of the offset
  double rms = 0;    // geometric residual over the used readings
  std::size_t used = 0;
};

// One least-squares pass over the readings with keep[i] set; readings
// are centred on `centre` first, for conditioning.
std::optional<Pass> solve(const std::vector<Eigen::Vector3d>& m, const std::vector<bool>& keep,
                          const Eigen::Vector3d& centre) {
  Eigen::Matrix4d n = Eigen::Matrix4d::Zero();
  Eigen::Vector4d rhs = Eigen::Vector4d::Zero();
  std::size_t used = 0;
  for (std::size_t i = 0; i < m.size(); ++i) {
    if (!keep[i]) continue;
    const Eigen::Vector3d p = m[i] - centre;
    const Eigen::Vector4d a(2 * p.x(), 2 * p.y(), 2 * p.z(), 1.0);
    n += a * a.transpose();
    rhs += a * p.squaredNorm();
    ++used;
  }
  if (used < 5) return std::nullopt;
  const Eigen::LDLT<Eigen::Matrix4d> ldlt(n);
  if (ldlt.info() != Eigen::Success) return std::nullopt;
  const Eigen::Vector4d x = ldlt.solve(rhs);
  if (!x.allFinite()) return std::nullopt;
  const Eigen::Vector3d b = x.head<3>();
  const double r2 = x[3] + b.squaredNorm();
  if (!(r2 > 0)) return std::nullopt;
  Pass out;
  out.offset = b + centre;
  out.radius = std::sqrt(r2);
  out.used = used;
  double algebraic = 0, geometric = 0;
  for (std::size_t i = 0; i < m.size(); ++i) {
    if (!keep[i]) continue;
    const Eigen::Vector3d p = m[i] - centre;
    const Eigen::Vector4d a(2 * p.x(), 2 * p.y(), 2 * p.z(), 1.0);
    const double e = a.dot(x) - p.squaredNorm();
    algebraic += e * e;
    const double g = (m[i] - out.offset).norm() - out.radius;
    geometric += g * g;
  }
  out.rms = std::sqrt(geometric / static_cast<double>(used));
  // cov(x) = σ² N⁻¹ with σ² the algebraic residual variance.
  const double var = algebraic / static_cast<double>(used - 4);
  const Eigen::Matrix4d cov = var * ldlt.solve(Eigen::Matrix4d::Identity());
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov.topLeftCorner<3, 3>());
  out.sigma = std::sqrt(std::max(0.0, eig.eigenvalues().maxCoeff()));
  if (!std::isfinite(out.sigma) || !std::isfinite(out.rms)) return std::nullopt;
  return out;
}

struct Ellipsoid {
  Eigen::Vector3d offset;
  Eigen::Matrix3d correction;  // volume-preserving W: |W (m − b)| ≈ radius
  double sigma = 0;            // worst-direction standard error of the offset
  double axis_deviation = 0;   // max |semi-axis / mean − 1|
  double rms = 0;              // geometric residual |W (m − b)| − radius
};

// Centre of the quadric v = (a b c d e f g h i) of
//   a x² + b y² + c z² + 2d xy + 2e xz + 2f yz + 2g x + 2h y + 2i z = 1.
Eigen::Vector3d quadric_centre(const Eigen::Matrix<double, 9, 1>& v, Eigen::Matrix3d* q_out) {
  Eigen::Matrix3d q;
  q << v[0], v[3], v[4], v[3], v[1], v[5], v[4], v[5], v[2];
  if (q_out) *q_out = q;
  return -q.ldlt().solve(Eigen::Vector3d(v[6], v[7], v[8]));
}

std::optional<Ellipsoid> fit_ellipsoid(const std::vector<Eigen::Vector3d>& m,
                                       const std::vector<bool>& keep,
                                       const Eigen::Vector3d& centre) {
  using Vec9 = Eigen::Matrix<double, 9, 1>;
  using Mat9 = Eigen::Matrix<double, 9, 9>;
  Mat9 n = Mat9::Zero();
  Vec9 rhs = Vec9::Zero();
  std::size_t used = 0;
  const auto row = [](const Eigen::Vector3d& p) {
    Vec9 a;
    a << p.x() * p.x(), p.y() * p.y(), p.z() * p.z(), 2 * p.x() * p.y(), 2 * p.x() * p.z(),
        2 * p.y() * p.z(), 2 * p.x(), 2 * p.y(), 2 * p.z();
    return a;
  };
  for (std::size_t i = 0; i < m.size(); ++i) {
    if (!keep[i]) continue;
    const Vec9 a = row(m[i] - centre);
    n += a * a.transpose();
    rhs += a;
    ++used;
  }
  if (used < 20) return std::nullopt;
  const Eigen::LDLT<Mat9> ldlt(n);
  if (ldlt.info() != Eigen::Success) return std::nullopt;
  const Vec9 v = ldlt.solve(rhs);
  if (!v.allFinite()) return std::nullopt;
  Eigen::Matrix3d q;
  const Eigen::Vector3d o = quadric_centre(v, &q);
  const double k = 1.0 + o.dot(q * o);
  if (!(k > 0) || !o.allFinite()) return std::nullopt;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> shape(q / k);
  const Eigen::Vector3d& lambda = shape.eigenvalues();
  if (!(lambda.minCoeff() > 0)) return std::nullopt;  // not an ellipsoid
  Ellipsoid e;
  e.offset = o + centre;
  // Semi-axes 1/√λ; W = R · (Q/k)^½ with R their geometric mean.
  const Eigen::Vector3d axes = lambda.cwiseSqrt().cwiseInverse();
  const double radius = std::cbrt(axes.prod());
  e.axis_deviation = (axes / (axes.sum() / 3.0) - Eigen::Vector3d::Ones()).cwiseAbs().maxCoeff();
  e.correction = radius * shape.eigenvectors() * lambda.cwiseSqrt().asDiagonal() *
                 shape.eigenvectors().transpose();
  double algebraic = 0, geometric = 0;
  for (std::size_t i = 0; i < m.size(); ++i) {
    if (!keep[i]) continue;
    const double r = row(m[i] - centre).dot(v) - 1.0;
    algebraic += r * r;
    const double g = (e.correction * (m[i] - e.offset)).norm() - radius;
    geometric += g * g;
  }
  e.rms = std::sqrt(geometric / static_cast<double>(used));
  // Offset covariance: J cov(v) Jᵀ, cov(v) = σ² N⁻¹, J by central
  // differences of the centre in the parameters.
  const Mat9 cov = (algebraic / static_cast<double>(used - 9)) * ldlt.solve(Mat9::Identity());
  Eigen::Matrix<double, 3, 9> j;
  for (int c = 0; c < 9; ++c) {
    const double h = 1e-6 * std::max(1e-12, std::abs(v[c]));
    Vec9 vp = v, vm = v;
    vp[c] += h;
    vm[c] -= h;
    j.col(c) = (quadric_centre(vp, nullptr) - quadric_centre(vm, nullptr)) / (2 * h);
  }
  const Eigen::Matrix3d cov_o = j * cov * j.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov_o);
  e.sigma = std::sqrt(std::max(0.0, eig.eigenvalues().maxCoeff()));
  if (!std::isfinite(e.sigma) || !std::isfinite(e.rms) || !e.correction.allFinite())
    return std::nullopt;
  return e;
}

constexpr const char* kNotSpanned = "the orientations do not span the sphere";

// Least median of squares: of the spheres through four readings, the one
// whose median radial residual over (a stride of) all readings is least.
// Returns the readings within 2.5 robust σ of it (at least min_outlier),
// or nullopt when no trial gave a sphere.
std::optional<std::vector<bool>> robust_inliers(const std::vector<Eigen::Vector3d>& m,
                                                const Eigen::Vector3d& centre, std::size_t trials,
                                                double min_outlier) {
  struct Sphere {
    Eigen::Vector3d b;
    double radius;
  };
  const auto solve = [&](const std::array<std::size_t, 4>& idx) -> std::optional<Sphere> {
    Eigen::Matrix4d a;
    Eigen::Vector4d rhs;
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector3d p = m[idx[static_cast<std::size_t>(k)]] - centre;
      a.row(k) << 2 * p.x(), 2 * p.y(), 2 * p.z(), 1.0;
      rhs[k] = p.squaredNorm();
    }
    const Eigen::FullPivLU<Eigen::Matrix4d> lu(a);
    if (lu.rank() < 4) return std::nullopt;
    const Eigen::Vector4d x = lu.solve(rhs);
    const double r2 = x[3] + x.head<3>().squaredNorm();
    if (!x.allFinite() || !(r2 > 0)) return std::nullopt;
    return Sphere{x.head<3>() + centre, std::sqrt(r2)};
  };
  const auto residual = [&](const Sphere& s, std::size_t i) {
    return std::abs((m[i] - s.b).norm() - s.radius);
  };
  const auto best = least_median<4, Sphere>(m.size(), trials, solve, residual);
  if (!best) return std::nullopt;
  // 1.4826 · median |residual| estimates σ for Gaussian residuals.
  const double limit = std::max(2.5 * 1.4826 * best->median, min_outlier);
  std::vector<bool> keep(m.size());
  for (std::size_t i = 0; i < m.size(); ++i) keep[i] = residual(best->best, i) <= limit;
  return keep;
}

// Sphere (then ellipsoid) fit starting from the readings with keep[i] set:
// a first pass, a trim of what it does not explain, a second pass and the
// acceptance tests. `keep` ends as the readings of the second pass.
// Readings with allowed[i] unset stay out.
std::optional<MagSphere> fit_from(const std::vector<Eigen::Vector3d>& m, std::vector<bool>& keep,
                                  const std::vector<bool>& allowed, const Eigen::Vector3d& centre,
                                  const MagSphereOptions& o, const char*& why) {
  for (std::size_t i = 0; i < m.size(); ++i) keep[i] = keep[i] && allowed[i];
  const auto first = solve(m, keep, centre);
  if (!first) return why = "the readings do not determine a sphere", std::nullopt;
  const double limit = std::max(o.outlier_factor * first->rms, o.min_outlier);
  for (std::size_t i = 0; i < m.size(); ++i)
    keep[i] = allowed[i] && std::abs((m[i] - first->offset).norm() - first->radius) <= limit;
  const auto second = solve(m, keep, centre);
  if (!second || second->used < std::max<std::size_t>(o.min_samples, 5))
    return why = "too few readings on the sphere", std::nullopt;
  if (!(second->sigma <= o.max_offset_sigma)) return why = kNotSpanned, std::nullopt;
  MagSphere s;
  s.offset = second->offset;
  s.radius = second->radius;
  s.rms_residual = second->rms;
  s.offset_sigma = second->sigma;
  s.used = second->used;
  if (o.ellipsoid) {
    const auto e = fit_ellipsoid(m, keep, centre);
    // The sphere's sigma counts its residual as noise. A residual well
    // above the ellipsoid's is the soft iron, which pulls the sphere's
    // centre off by up to radius × distortion where the orientations are
    // thin (3.5 µT on a simulated upper-arm IMU whose sphere sigma said
    // 0.06): then the ellipsoid is the better offset at a looser sigma.
    const bool soft_iron_seen = e && s.rms_residual > o.soft_iron_residual_ratio * e->rms;
    const double sigma_limit =
        soft_iron_seen ? o.soft_iron_sigma_factor * o.max_offset_sigma : o.max_offset_sigma;
    if (e && e->sigma <= sigma_limit && e->axis_deviation <= o.max_axis_deviation) {
      s.offset = e->offset;
      s.correction = e->correction;
      s.rms_residual = e->rms;
      s.offset_sigma = e->sigma;
      s.ellipsoid = true;
    }
  }
  // The residual of the surface used: soft iron leaves a sphere's well
  // above noise, a disturbance leaves the ellipsoid's there too.
  if (!(s.rms_residual <= o.max_rms_fraction * s.radius))
    return why = "the readings do not lie on a sphere", std::nullopt;
  return s;
}

}  // namespace

void MagSphereFit::add(const Eigen::Vector3d& m) {
  if (!m.allFinite()) {
    ++rejected_;
    return;
  }
  samples_.push_back(m);  // without a vertical, up_ stays shorter: no alignment
}

void MagSphereFit::add(const Eigen::Vector3d& m, const Eigen::Vector3d& up) {
  if (up.allFinite() && up_.size() == samples_.size() && m.allFinite()) up_.push_back(up);
  add(m);
}

void MagSphereFit::add(const Eigen::Vector3d& m, const Eigen::Quaterniond& q) {
  if (q.coeffs().allFinite() && q_.size() == samples_.size() && m.allFinite()) q_.push_back(q);
  add(m, q.conjugate() * Eigen::Vector3d::UnitZ());
}

void MagSphereFit::clear() {
  samples_.clear();
  up_.clear();
  q_.clear();
  rejected_ = 0;
}

std::optional<MagSphere> MagSphereFit::fit(const MagSphereOptions& o, std::string* error) const {
  const auto fail = [&](const char* why) -> std::optional<MagSphere> {
    if (error) *error = why;
    return std::nullopt;
  };
  if (samples_.size() < std::max<std::size_t>(o.min_samples, 5)) return fail("too few readings");
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& m : samples_) centre += m;
  centre /= static_cast<double>(samples_.size());

  // Least squares from all readings; when the answer is that they do not
  // lie on one sphere, again from the robust start.
  const char* why = nullptr;
  std::vector<bool> allowed(samples_.size(), true);
  std::optional<MagWorldTrim> world;
  if (o.world_trim && q_.size() == samples_.size()) {
    world = trim_to_world_field(samples_, q_, o.world);
    if (world) allowed = world->keep;
  }
  std::vector<bool> keep(samples_.size(), true);
  auto s = fit_from(samples_, keep, allowed, centre, o, why);
  if (!s && o.robust_trials > 0 && why != kNotSpanned) {
    if (auto robust = robust_inliers(samples_, centre, o.robust_trials, o.min_outlier)) {
      keep = std::move(*robust);
      s = fit_from(samples_, keep, allowed, centre, o, why);
      if (s) s->robust = true;
    }
  }
  // Readings left out thin the orientations the sphere and the ellipsoid
  // see; the world-frame fit also uses each reading's direction (see
  // MagSphereOptions::world_trim). Also where the sphere failed: on
  // run-mocap seed 3 those fits took the arm mean from 1.41° to 0.99°.
  // It is judged by the sphere's own tests, on its own residual and
  // standard error; refused, the sphere's result (if any) stands.
  if (world && world->kept < samples_.size() && world->kept >= o.min_samples) {
    const double field = world->field.norm();
    if (!(world->offset_sigma <= o.max_offset_sigma)) {
      if (!s) why = "the orientations do not determine the world-frame fit";
    } else if (!(world->rms_residual <= o.max_rms_fraction * field)) {
      if (!s) why = "the readings do not agree with one field in the world frame";
    } else {
      if (!s) s.emplace();
      s->offset = world->offset;
      s->correction = world->correction;
      s->radius = field;
      s->rms_residual = world->rms_residual;
      s->offset_sigma = world->offset_sigma;
      s->used = world->kept;
      s->ellipsoid = false;
      s->robust = false;
      s->world = true;
      keep = world->keep;
    }
  }
  if (!s) return fail(why);
  if (o.align_to_gravity) {
    if (up_.size() == samples_.size()) {
      std::vector<Eigen::Vector3d> fields(samples_.size());
      for (std::size_t i = 0; i < samples_.size(); ++i)
        fields[i] = s->correction * (samples_[i] - s->offset);
      s->alignment = align_to_gravity(fields, up_, keep, o.alignment, &s->alignment_error);
      if (s->alignment) s->correction = s->alignment->rotation * s->correction;
    } else {
      s->alignment_error = "no vertical with the readings";
    }
  }
  return s;
}

}  // namespace demtrack::fusion
