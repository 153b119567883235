// C² curves through samples taken at uniform times, for clips recorded at
// 24–120 fps that simulated accelerometers and gyroscopes differentiate
// twice: linear or slerp interpolation has velocity jumps at every frame
// boundary, which show up as acceleration spikes.
//
// CubicSpline: the natural cubic spline through vector samples (every
// coordinate its own spline; zero second derivative at both ends).
//
// Rotations go through rotation-vector coordinates (the rotation part of
// the DEM, fusion/dem.hpp) relative to a fixed reference: q = ref ·
// exp(v), with v made continuous from sample to sample (of the vectors
// v̂(θ + 2πn) that give the same rotation, the one nearest the previous
// sample's), so a joint turning past π relative to the reference stays
// smooth. exp is smooth everywhere, so a C² spline of v is a C² curve of
// rotations.
#pragma once

#include <Eigen/Geometry>
#include <cstddef>
#include <span>
#include <vector>

namespace demtrack::sim {

class CubicSpline {
 public:
  CubicSpline() = default;
  /// `samples`: frames × dims values, frame after frame, at t_k = k·dt
  /// (dt in s, > 0). At least one frame.
  CubicSpline(std::size_t dims, std::vector<double> samples, double dt);

  std::size_t dims() const { return dims_; }
  std::size_t frames() const { return dims_ == 0 ? 0 : y_.size() / dims_; }
  double duration() const;  ///< (frames − 1)·dt, s
  /// The curve at t (s), clamped to [0, duration()]; out has dims() values.
  void eval(double t, std::span<double> out) const;

 private:
  std::size_t dims_ = 0;
  double dt_ = 1;
  std::vector<double> y_;  // samples
  std::vector<double> m_;  // second derivatives at the samples, same layout
};

/// Continuous rotation-vector coordinates (rad) of `q` relative to `ref`:
/// ref · exp_rot(v_k) = q_k (as rotations), v_k the representative
/// nearest v_{k−1}. Quaternions map the same pair of frames as `ref`.
std::vector<Eigen::Vector3d> rotation_coordinates(std::span<const Eigen::Quaterniond> q,
                                                  const Eigen::Quaterniond& ref);

/// The representative of log(ref⁻¹ q) (rad) nearest `previous`.
Eigen::Vector3d nearest_rotation_vector(const Eigen::Quaterniond& ref, const Eigen::Quaterniond& q,
                                        const Eigen::Vector3d& previous);

}  // namespace demtrack::sim
