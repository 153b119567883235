#include "fusion/orientation_mag_world_trim.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <Eigen/QR>
#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "fusion/fixed_seed_draw.hpp"
#include "fusion/least_median.hpp"

namespace demtrack::fusion {
namespace {

// The unknowns x = (E, c, B₀, Ḃ) of R_i ((I + E) m_i − c) = B₀ + τ_i Ḃ:
// the soft-iron correction W = I + E (its distortion of a few percent
// would otherwise be most of the residual) with trace E = 0 (so W = 0,
// B₀ = 0 is not a solution; the scale stays that of the readings), and
// c = W b. E enters as its eight entries other than E₂₂ = −E₀₀ − E₁₁.
constexpr int kUnknowns = 17;
constexpr std::size_t kMinimal = 6;  // readings whose 18 rows determine x
using MatrixXx = Eigen::Matrix<double, kUnknowns, kUnknowns>;
using VectorX = Eigen::Matrix<double, kUnknowns, 1>;
using Rows = Eigen::Matrix<double, 3, kUnknowns>;
using MinimalRows = Eigen::Matrix<double, 3 * kMinimal, kUnknowns>;

// (row, column) of E's free entries, in x's order.
constexpr std::array<std::pair<int, int>, 8> kFreeEntries = {
    {{0, 0}, {1, 0}, {2, 0}, {0, 1}, {1, 1}, {2, 1}, {0, 2}, {1, 2}}};

struct Model {
  Eigen::Matrix3d w;  // soft-iron correction
  Eigen::Vector3d c, field, turn;
};

Model model(const VectorX& x) {
  Model out;
  out.w.setIdentity();
  for (std::size_t k = 0; k < kFreeEntries.size(); ++k)
    out.w(kFreeEntries[k].first, kFreeEntries[k].second) += x[static_cast<Eigen::Index>(k)];
  out.w(2, 2) -= x[0] + x[4];
  out.c = x.segment<3>(8);
  out.field = x.segment<3>(11);
  out.turn = x.tail<3>();
  return out;
}

// Reading i's three rows, as A_i x = y_i with y_i = −R_i m_i: E's entry
// (k, l) contributes m_l R e_k, E₂₂'s share goes to E₀₀'s and E₁₁'s.
Rows rows(const Eigen::Matrix3d& r, const Eigen::Vector3d& m, double tau) {
  Rows a;
  for (std::size_t k = 0; k < kFreeEntries.size(); ++k) {
    const auto [row, col] = kFreeEntries[k];
    a.col(static_cast<Eigen::Index>(k)) = m[col] * r.col(row);
  }
  a.col(0) -= m[2] * r.col(2);
  a.col(4) -= m[2] * r.col(2);
  a.middleCols<3>(8) = -r;
  a.middleCols<3>(11) = -Eigen::Matrix3d::Identity();
  a.rightCols<3>() = -tau * Eigen::Matrix3d::Identity();
  return a;
}

class Readings {
 public:
  Readings(const std::vector<Eigen::Vector3d>& m, const std::vector<Eigen::Quaterniond>& q)
      : m_(m), r_(q.size()) {
    for (std::size_t i = 0; i < q.size(); ++i) r_[i] = q[i].normalized().toRotationMatrix();
  }
  std::size_t size() const { return m_.size(); }
  double tau(std::size_t i) const {
    return m_.size() < 2 ? 0.0 : static_cast<double>(i) / static_cast<double>(m_.size() - 1) - 0.5;
  }
  Rows a(std::size_t i) const { return rows(r_[i], m_[i], tau(i)); }
  Eigen::Vector3d y(std::size_t i) const { return -(r_[i] * m_[i]); }
  double residual(const Model& x, std::size_t i) const {
    return (r_[i] * (x.w * m_[i] - x.c) - x.field - tau(i) * x.turn).norm();
  }

 private:
  const std::vector<Eigen::Vector3d>& m_;
  std::vector<Eigen::Matrix3d> r_;
};

double lower_quartile(std::vector<double>& v) {
  const auto at = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 4);
  std::nth_element(v.begin(), at, v.end());
  return *at;
}

// Least median of residuals over solutions through kMinimal readings.
std::optional<Model> robust_start(const Readings& d, const MagWorldTrimOptions& o) {
  const auto solve = [&](const std::array<std::size_t, kMinimal>& idx) -> std::optional<Model> {
    MinimalRows a;
    Eigen::Matrix<double, 3 * kMinimal, 1> y;
    for (std::size_t k = 0; k < kMinimal; ++k) {
      a.middleRows<3>(static_cast<Eigen::Index>(3 * k)) = d.a(idx[k]);
      y.segment<3>(static_cast<Eigen::Index>(3 * k)) = d.y(idx[k]);
    }
    const Eigen::ColPivHouseholderQR<MinimalRows> qr(a);
    if (qr.rank() < kUnknowns) return std::nullopt;
    const VectorX x = qr.solve(y);
    if (!x.allFinite()) return std::nullopt;
    return model(x);
  };
  const auto residual = [&](const Model& x, std::size_t i) { return d.residual(x, i); };
  const auto best = least_median<kMinimal, Model>(d.size(), o.trials, solve, residual);
  if (!best) return std::nullopt;
  return best->best;
}

// The solution through sets of three blocks of consecutive readings
// (see the header) that leaves the least start_quantile residual
// (LeastQuantile); nullopt for fewer than six blocks or when no
// set determines one.
std::optional<Model> block_start(const Readings& d, const MagWorldTrimOptions& o) {
  constexpr std::size_t kSet = 3;
  const std::size_t block = std::max<std::size_t>(o.block_readings, 1);
  const std::size_t blocks = d.size() / block;
  if (blocks < 2 * kSet) return std::nullopt;
  // Each block's normal equations once; a set's are their sums.
  std::vector<MatrixXx> normal(blocks, MatrixXx::Zero());
  std::vector<VectorX> rhs(blocks, VectorX::Zero());
  for (std::size_t i = 0; i < blocks * block; ++i) {
    const Rows a = d.a(i);
    normal[i / block] += a.transpose() * a;
    rhs[i / block] += a.transpose() * d.y(i);
  }
  std::vector<std::array<std::size_t, kSet>> sets;
  if (blocks * (blocks - 1) * (blocks - 2) / 6 <= o.max_block_sets) {
    for (std::size_t a = 0; a < blocks; ++a)
      for (std::size_t b = a + 1; b < blocks; ++b)
        for (std::size_t c = b + 1; c < blocks; ++c) sets.push_back({a, b, c});
  } else {
    FixedSeedDraw draw;
    for (std::size_t t = 0; t < o.max_block_sets; ++t) sets.push_back(draw.distinct<kSet>(blocks));
  }
  LeastQuantile score(d.size(), o.start_quantile);
  std::optional<Model> best;
  for (const auto& set : sets) {
    MatrixXx n = MatrixXx::Zero();
    VectorX y = VectorX::Zero();
    for (const std::size_t b : set) {
      n += normal[b];
      y += rhs[b];
    }
    // Orientations that leave an unknown free give no solution (a pivot
    // vanishing against the largest).
    const Eigen::LDLT<MatrixXx> ldlt(n);
    if (ldlt.info() != Eigen::Success) continue;
    const auto pivots = ldlt.vectorD().cwiseAbs();
    if (!(pivots.minCoeff() > 1e-9 * pivots.maxCoeff())) continue;
    const VectorX x = ldlt.solve(y);
    if (!x.allFinite()) continue;
    const Model m = model(x);
    if (score.improves([&](std::size_t i) { return d.residual(m, i); })) best = m;
  }
  return best;
}

// The normal matrix Σ A_iᵀ A_i of the kept readings.
MatrixXx normal_matrix(const Readings& d, const std::vector<bool>& keep) {
  MatrixXx n = MatrixXx::Zero();
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (!keep[i]) continue;
    const Rows a = d.a(i);
    n += a.transpose() * a;
  }
  return n;
}

std::optional<Model> least_squares(const Readings& d, const std::vector<bool>& keep) {
  VectorX rhs = VectorX::Zero();
  std::size_t used = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    if (!keep[i]) continue;
    rhs += d.a(i).transpose() * d.y(i);
    ++used;
  }
  if (used < kMinimal) return std::nullopt;
  const Eigen::LDLT<MatrixXx> ldlt(normal_matrix(d, keep));
  if (ldlt.info() != Eigen::Success) return std::nullopt;
  const VectorX x = ldlt.solve(rhs);
  if (!x.allFinite()) return std::nullopt;
  return model(x);
}

// The readings within the limit of `x`: o.quartile_factor lower-quartile
// residuals, at least o.min_fraction of the field.
std::size_t inliers(const Readings& d, const Model& x, const MagWorldTrimOptions& o,
                    std::vector<bool>& keep, double& limit) {
  std::vector<double> r(d.size());
  for (std::size_t i = 0; i < d.size(); ++i) r[i] = d.residual(x, i);
  std::vector<double> sorted = r;
  limit = std::max(o.quartile_factor * lower_quartile(sorted), o.min_fraction * x.field.norm());
  std::size_t kept = 0;
  for (std::size_t i = 0; i < d.size(); ++i) {
    keep[i] = r[i] <= limit;
    kept += keep[i] ? 1 : 0;
  }
  return kept;
}

// The per-axis RMS residual of out's kept readings and the standard error
// of its offset in the worst direction: cov(x) = σ² N⁻¹ with σ² the residual
// variance per row; b = W⁻¹ c, so db = W⁻¹ (dc − dW b).
void diagnostics(const Readings& d, const Model& x, MagWorldTrim& out) {
  const Eigen::Vector3d& b = out.offset;
  double sum = 0;
  for (std::size_t i = 0; i < d.size(); ++i)
    if (out.keep[i]) sum += std::pow(d.residual(x, i), 2);
  const double rows = 3.0 * static_cast<double>(out.kept);
  out.rms_residual = std::sqrt(sum / rows);
  out.offset_sigma = INFINITY;
  if (rows <= kUnknowns) return;
  const Eigen::LDLT<MatrixXx> ldlt(normal_matrix(d, out.keep));
  if (ldlt.info() != Eigen::Success) return;
  const MatrixXx cov = (sum / (rows - kUnknowns)) * ldlt.solve(MatrixXx::Identity());
  const Eigen::Matrix3d w_inv = x.w.inverse();
  Eigen::Matrix<double, 3, kUnknowns> j = Eigen::Matrix<double, 3, kUnknowns>::Zero();
  for (std::size_t k = 0; k < kFreeEntries.size(); ++k) {
    Eigen::Matrix3d dw = Eigen::Matrix3d::Zero();
    dw(kFreeEntries[k].first, kFreeEntries[k].second) = 1;
    if (k == 0 || k == 4) dw(2, 2) = -1;  // E₂₂ = −E₀₀ − E₁₁
    j.col(static_cast<Eigen::Index>(k)) = -w_inv * (dw * b);
  }
  j.middleCols<3>(8) = w_inv;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(j * cov * j.transpose());
  const double sigma = std::sqrt(std::max(0.0, eig.eigenvalues().maxCoeff()));
  if (std::isfinite(sigma)) out.offset_sigma = sigma;
}

}  // namespace

std::optional<MagWorldTrim> trim_to_world_field(const std::vector<Eigen::Vector3d>& m,
                                                const std::vector<Eigen::Quaterniond>& q,
                                                const MagWorldTrimOptions& o) {
  if (m.size() != q.size() || m.size() < 2 * kMinimal) return std::nullopt;
  const Readings d(m, q);
  std::optional<Model> x = block_start(d, o);
  if (!x) x = robust_start(d, o);
  if (!x) return std::nullopt;
  MagWorldTrim out;
  out.keep.assign(m.size(), false);
  // Two refinements: least squares over what the current solution
  // explains, then the limit again from the better solution.
  for (int pass = 0; pass < 2; ++pass) {
    out.kept = inliers(d, *x, o, out.keep, out.limit);
    auto refined = least_squares(d, out.keep);
    if (!refined) return std::nullopt;
    x = refined;
  }
  out.kept = inliers(d, *x, o, out.keep, out.limit);
  const Eigen::FullPivLU<Eigen::Matrix3d> w(x->w);
  if (!w.isInvertible()) return std::nullopt;
  out.offset = w.solve(x->c);
  out.field = x->field;
  out.correction = x->w;
  diagnostics(d, *x, out);
  return out;
}

}  // namespace demtrack::fusion
