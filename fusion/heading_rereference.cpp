#include "fusion/heading_rereference.hpp"

#include <cmath>
#include <numbers>

namespace demtrack::fusion {

double rereference_headings(Fuser& fuser, const std::vector<StaticPoseCapture>& captures,
                            const std::vector<MultiPoseImuResult>& refined) {
  if (captures.empty()) return 0.0;
  BodyCalibration cal = fuser.body_calibration();
  const std::size_t n = fuser.config().imus.size();
  double largest = 0.0;
  for (std::size_t i = 0; i < n && i < cal.imus.size(); ++i) {
    BodyCalibration::Imu& imu = cal.imus[i];
    const ImuTrackOptions& o = fuser.config().imus[i].track;
    if (!imu.calibrated || !o.use_magnetometer || o.use_device_orientation) continue;
    const bool multi = i < refined.size() && refined[i].refined;
    if (multi && refined[i].heading_outlier) continue;
    // δ at the poses the heading came from: all of them (refine_mounting's
    // circular mean) or the last (Fuser::calibrate's single pose).
    double s = 0, c = 0;
    bool complete = true;
    const std::size_t first = multi ? 0 : captures.size() - 1;
    for (std::size_t k = first; k < captures.size(); ++k) {
      const auto& offsets = captures[k].heading_offset;
      if (i >= offsets.size() || !offsets[i]) {
        complete = false;
        break;
      }
      s += std::sin(*offsets[i]);
      c += std::cos(*offsets[i]);
    }
    if (!complete) continue;
    const double then = std::atan2(s, c);
    const double change =
        std::remainder(fuser.imu_track(i).filter().heading_offset() - then, 2 * std::numbers::pi);
    imu.heading = std::remainder(imu.heading + change, 2 * std::numbers::pi);
    largest = std::max(largest, std::abs(change));
  }
  if (largest > 0.0) fuser.set_body_calibration(cal);
  return largest;
}

}  // namespace demtrack::fusion
