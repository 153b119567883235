// Shared by the pipeline suites: the station of pipeline_station.hpp plus
// GoogleTest-side helpers and frame checks (NaN scan, bitwise equality).
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "devices/dbc/dbc_parser.hpp"
#include "devices/dbc/mti_can_decoder.hpp"
#include "devices/glove_5dt/glove_5dt.hpp"
#include "devices/hid/hid_sensor.hpp"
#include "devices/hid/hid_sensor_hub.hpp"
#include "devices/pipeline/pipeline.hpp"
#include "devices/profiles/device_profile.hpp"
#include "devices/xbus/xbus_frame.hpp"
#include "devices/xbus/xbus_mtdata2.hpp"
#include "tests/devices/pipeline_station.hpp"

namespace demtrack::pipeline_test {

inline MtiCanLayout shipped_mti_layout() {
  auto r = dbc::parse_file(kRoot + "/devices/dbc/xsens_mti680.dbc");
  EXPECT_TRUE(r.database);
  std::string why;
  auto l = MtiCanLayout::bind(std::make_shared<const dbc::Database>(std::move(*r.database)), why);
  EXPECT_TRUE(l) << why;
  return std::move(*l);
}

/// Every double of every joint of a frame is finite.
inline bool frame_is_finite(const fusion::Frame& f) {
  for (const fusion::JointState& j : f.joints) {
    const bool ok = j.local.real.coeffs().allFinite() && j.local.dual.coeffs().allFinite() &&
                    j.pose.rot.allFinite() && j.pose.lin.allFinite() && j.twist.ang.allFinite() &&
                    j.twist.lin.allFinite() && j.rates.rot.allFinite() && j.rates.lin.allFinite() &&
                    j.world.real.coeffs().allFinite() && j.world.dual.coeffs().allFinite() &&
                    j.angular_velocity_world.allFinite() && j.velocity_world.allFinite();
    if (!ok) return false;
  }
  return true;
}

/// The doubles of a frame, in a fixed order, for bitwise comparison.
inline std::vector<double> frame_doubles(const fusion::Frame& f) {
  std::vector<double> v;
  v.reserve(f.joints.size() * 40);
  const auto put = [&v](const auto& m) {
    for (Eigen::Index i = 0; i < m.size(); ++i) v.push_back(m.data()[i]);
  };
  for (const fusion::JointState& j : f.joints) {
    put(j.local.real.coeffs());
    put(j.local.dual.coeffs());
    put(j.pose.rot);
    put(j.pose.lin);
    put(j.twist.ang);
    put(j.twist.lin);
    put(j.rates.rot);
    put(j.rates.lin);
    put(j.world.real.coeffs());
    put(j.world.dual.coeffs());
    put(j.angular_velocity_world);
    put(j.velocity_world);
  }
  return v;
}

/// What a frame callback keeps: time, sequence, flags and every double.
struct FrameRecord {
  std::int64_t t_ns = 0;
  std::uint64_t seq = 0;
  std::vector<double> values;
  std::vector<std::uint8_t> flags;

  static FrameRecord of(const fusion::Frame& f) {
    FrameRecord r{f.t_ns, f.seq, frame_doubles(f), {}};
    for (const fusion::JointState& j : f.joints) {
      r.flags.push_back(static_cast<std::uint8_t>(
          j.flags.orientation_valid | j.flags.orientation_tracked << 1 |
          j.flags.angular_velocity_valid << 2 | j.flags.linear_velocity_valid << 3 |
          j.flags.limit_active << 4));
      r.flags.push_back(static_cast<std::uint8_t>(j.flags.source));
    }
    return r;
  }
  /// Bitwise equality of all doubles (memcmp: NaN-safe, −0 ≠ +0).
  friend bool operator==(const FrameRecord& a, const FrameRecord& b) {
    return a.t_ns == b.t_ns && a.seq == b.seq && a.flags == b.flags &&
           a.values.size() == b.values.size() &&
           std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(double)) == 0;
  }
};

}  // namespace demtrack::pipeline_test
