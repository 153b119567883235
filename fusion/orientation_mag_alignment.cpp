#include "fusion/orientation_mag_alignment.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace demtrack::fusion {
namespace {

// Gauss–Newton steps on θ: the linearisation error of one step is
// second order in |θ| (a few degrees), so three steps reach the noise.
constexpr int kIterations = 3;

// RMS of the angle between the vertical and A wᵢ about its mean, rad.
double dip_rms(const std::vector<Eigen::Vector3d>& w, const std::vector<Eigen::Vector3d>& u,
               const Eigen::Matrix3d& a) {
  double sum = 0, sum2 = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const double angle = std::acos(std::clamp(u[i].dot(a * w[i]), -1.0, 1.0));
    sum += angle;
    sum2 += angle * angle;
  }
  const double n = static_cast<double>(w.size());
  const double mean = sum / n;
  return std::sqrt(std::max(0.0, sum2 / n - mean * mean));
}

}  // namespace

std::optional<MagAlignment> align_to_gravity(const std::vector<Eigen::Vector3d>& fields,
                                             const std::vector<Eigen::Vector3d>& up,
                                             const std::vector<bool>& keep,
                                             const MagAlignmentOptions& o, std::string* error) {
  const auto fail = [&](const char* why) -> std::optional<MagAlignment> {
    if (error) *error = why;
    return std::nullopt;
  };
  std::vector<Eigen::Vector3d> w, u;
  const std::size_t n_all = std::min({fields.size(), up.size(), keep.size()});
  for (std::size_t i = 0; i < n_all; ++i) {
    const double f = fields[i].norm();
    const double g = up[i].norm();
    if (!keep[i] || !(f > 0) || !(std::abs(g - 1.0) < 1e-3) || !fields[i].allFinite()) continue;
    w.push_back(fields[i] / f);
    u.push_back(up[i] / g);
  }
  if (w.size() < std::max<std::size_t>(o.min_samples, 5)) return fail("too few readings");

  // Normal equations of the linearised problem at the current A.
  Eigen::Matrix4d n;
  Eigen::Vector4d rhs;
  const auto normal_equations = [&](const Eigen::Matrix3d& a) {
    n.setZero();
    rhs.setZero();
    for (std::size_t i = 0; i < w.size(); ++i) {
      const Eigen::Vector3d wr = a * w[i];
      Eigen::Vector4d j;
      j << wr.cross(u[i]), -1.0;
      n += j * j.transpose();
      rhs += j * -u[i].dot(wr);
    }
  };
  Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
  for (int it = 0; it < kIterations; ++it) {
    normal_equations(a);
    const Eigen::LDLT<Eigen::Matrix4d> ldlt(n);
    if (ldlt.info() != Eigen::Success) return fail("the orientations do not determine it");
    const Eigen::Vector4d x = ldlt.solve(rhs);
    if (!x.allFinite()) return fail("the orientations do not determine it");
    const Eigen::Vector3d theta = x.head<3>();
    const double angle = theta.norm();
    if (angle > 0) a = Eigen::AngleAxisd(angle, theta / angle).toRotationMatrix() * a;
  }

  // Standard error at the final A: the normal equations there and the
  // residual about the mean dip (rhs's last entry sums uᵢ·(A wᵢ)).
  normal_equations(a);
  const double mean = rhs[3] / static_cast<double>(w.size());
  double var = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const double e = u[i].dot(a * w[i]) - mean;
    var += e * e;
  }
  var /= static_cast<double>(w.size() - 4);
  // By eigenvalues, not LDLT: a direction the orientations leave free
  // (turning about the vertical alone) is a zero pivot LDLT would solve as
  // zero, hiding that θ along it is unknown.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix4d> normal(n);
  const Eigen::Vector4d lambda = normal.eigenvalues();
  if (!(lambda.minCoeff() > 1e-12 * lambda.maxCoeff()))
    return fail("the orientations do not determine it");
  const Eigen::Matrix4d cov = var * normal.eigenvectors() * lambda.cwiseInverse().asDiagonal() *
                              normal.eigenvectors().transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov.topLeftCorner<3, 3>());

  MagAlignment out;
  out.rotation = a;
  out.angle_rad = Eigen::AngleAxisd(a).angle();
  out.sigma_rad = std::sqrt(std::max(0.0, eig.eigenvalues().maxCoeff()));
  out.dip_rms_before_rad = dip_rms(w, u, Eigen::Matrix3d::Identity());
  out.dip_rms_after_rad = dip_rms(w, u, a);
  if (!std::isfinite(out.sigma_rad) || !(out.sigma_rad <= o.max_sigma_rad))
    return fail("the orientations do not determine it");
  if (!(out.angle_rad <= o.max_angle_rad)) return fail("the rotation is implausibly large");
  if (!(out.dip_rms_after_rad < out.dip_rms_before_rad))
    return fail("it does not make the dip more constant");
  return out;
}

}  // namespace demtrack::fusion
