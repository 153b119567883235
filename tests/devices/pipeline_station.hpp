// A simulated tracking station for the pipeline suites and benchmark:
// Xsens USB IMUs and 5DT gloves from the shipped profiles, synthetic
// motion turned into device bytes by each codec's own encoder, merged into
// one time-ordered packet stream. No GoogleTest here (the benchmark uses
// it too): failures throw std::runtime_error.
#pragma once

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "devices/glove_5dt/glove_5dt.hpp"
#include "devices/pipeline/pipeline.hpp"
#include "devices/profiles/device_profile.hpp"
#include "devices/xbus/xbus_frame.hpp"
#include "devices/xbus/xbus_mtdata2.hpp"
#include "tests/source_root.hpp"

namespace demtrack::pipeline_test {

inline const std::string kRoot = demtrack::test::source_root();

/// A shipped profile (devices/profiles/<name>.toml).
inline DeviceProfile shipped_profile(const std::string& name) {
  const ProfileLoadResult r = load_profile(kRoot + "/devices/profiles/" + name + ".toml");
  if (!r.profile) {
    throw std::runtime_error(name + ": " +
                             (r.errors.empty() ? std::string("?") : r.errors.front().to_string()));
  }
  return *r.profile;
}

/// An Xsens USB IMU slot on `segment`.
inline PipelineDevice xbus_device(const std::string& slot, const std::string& segment) {
  PipelineDevice d;
  d.slot = slot;
  d.profile = shipped_profile("xsens-mti-usb");
  d.profile.imus.at(0).segment = segment;
  return d;
}

/// A 5DT Ultra glove slot; `left` picks the profile's hand.
inline PipelineDevice glove_device(const std::string& slot, bool left, int sensors = 14) {
  PipelineDevice d;
  d.slot = slot;
  d.profile = shipped_profile("5dt-ultra-" + std::to_string(sensors) + (left ? "-left" : "-right"));
  return d;
}

/// A deterministic, physically consistent IMU motion: the sensor turns
/// about earth z at `rate` rad/s (plus a fixed tilt per index); gyro,
/// accel (gravity) and mag (a fixed ENU field) follow from the attitude.
inline ImuSample synthetic_imu(int index, std::int64_t t_ns, std::uint32_t counter,
                               double rate = 0.4) {
  const double t = static_cast<double>(t_ns) * 1e-9;
  const Eigen::Quaterniond tilt(Eigen::AngleAxisd(0.1 * index, Eigen::Vector3d::UnitX()));
  const Eigen::Quaterniond q =
      (Eigen::Quaterniond(Eigen::AngleAxisd(rate * t + 0.3 * index, Eigen::Vector3d::UnitZ())) *
       tilt)
          .normalized();
  ImuSample s;
  s.host_ns = t_ns;
  s.device_ns = t_ns;
  s.counter = counter;
  s.orientation = q;
  s.frame = EarthFrame::enu;
  s.gyro = q.conjugate() * Eigen::Vector3d(0, 0, rate);
  s.accel = q.conjugate() * Eigen::Vector3d(0, 0, 9.81);
  s.mag = q.conjugate() * Eigen::Vector3d(0, 0.45, -0.9);
  s.mag_unit = MagUnit::normalized;
  s.status.orientation_valid = true;
  return s;
}

/// A 14-sensor glove sample whose sensors bend with `bend` in [0, 1].
inline GloveSample synthetic_glove(Hand hand, std::int64_t t_ns, double bend) {
  GloveSample g;
  g.host_ns = t_ns;
  g.hand = hand;
  for (std::size_t i = 0; i < 14; ++i) {
    const double v = std::clamp(bend * (0.6 + 0.03 * static_cast<double>(i)), 0.0, 1.0);
    const double raw = std::round(4095.0 * v);
    g.set(static_cast<GloveSensor>(i), raw, raw / 4096.0);
  }
  return g;
}

/// The MTData2 message an MTi sends for `sample` with `output`.
inline xbus::Message xbus_message(const ImuSample& sample,
                                  const xbus::OutputConfiguration& output) {
  xbus::Message m;
  m.mid = xbus::mid::kMtData2;
  const std::string why = xbus::encode_mtdata2(sample, output, m.data);
  if (!why.empty()) throw std::runtime_error(why);
  return m;
}

/// One USB bulk IN transfer carrying `message`.
inline Packet xbus_packet(const std::string& device_id, std::int64_t t_ns,
                          const xbus::Message& message) {
  Packet p;
  p.device_id = device_id;
  p.transport = Transport::usb;
  p.kind = PacketKind::usb_in;
  p.endpoint = 0x81;
  p.t_ns = t_ns;
  p.bytes = xbus::encode(message);
  return p;
}

inline Packet xbus_packet(const std::string& device_id, const ImuSample& sample,
                          const xbus::OutputConfiguration& output) {
  return xbus_packet(device_id, sample.host_ns, xbus_message(sample, output));
}

inline Packet glove_packet(const std::string& device_id, const Glove5dtModel& model,
                           const GloveSample& sample) {
  const auto report = encode_5dt_report(model, sample);
  Packet p;
  p.device_id = device_id;
  p.transport = Transport::hid;
  p.kind = PacketKind::hid_input;
  p.t_ns = sample.host_ns;
  p.bytes.assign(report.begin(), report.end());
  return p;
}

/// The station: `imus` Xsens USB IMUs (slots "imu0".., at most 6) and
/// optionally two 14-sensor gloves ("left_glove", "right_glove").
struct Station {
  int imus = 6;
  bool gloves = true;
  std::int64_t imu_period_ns = 10'000'000;  ///< 100 Hz
  double glove_rate_hz = 75.0;
  /// Glove bend (0..1) over time; default a slow open-close.
  std::function<double(std::int64_t)> bend = [](std::int64_t t) {
    return 0.5 + 0.4 * std::sin(2.0 * 3.141592653589793 * 0.5 * static_cast<double>(t) * 1e-9);
  };

  static constexpr std::array<const char*, 6> kSegments = {
      "pelvis", "chest", "left_upper_arm", "left_forearm", "right_upper_arm", "right_forearm"};

  std::string imu_slot(int i) const { return "imu" + std::to_string(i); }
  std::string imu_device_id(int i) const { return "usb:1-" + std::to_string(i + 1) + ":mti"; }
  static std::string glove_slot(bool left) { return left ? "left_glove" : "right_glove"; }
  static std::string glove_device_id(bool left) {
    return left ? "hid:5dt-left-0001" : "hid:5dt-right-0001";
  }

  std::vector<PipelineDevice> devices() const {
    std::vector<PipelineDevice> v;
    v.reserve(static_cast<std::size_t>(imus) + 2);
    for (int i = 0; i < imus; ++i) v.push_back(xbus_device(imu_slot(i), kSegments.at(i)));
    if (gloves) {
      v.push_back(glove_device(glove_slot(true), true));
      v.push_back(glove_device(glove_slot(false), false));
    }
    return v;
  }

  PipelineConfig config() const {
    PipelineConfig c;
    c.devices = devices();
    return c;
  }

  /// Attaches every device under its device id; throws on failure.
  void attach(Pipeline& p) const {
    const auto check = [](std::optional<std::string> e) {
      if (e) throw std::runtime_error(*e);
    };
    for (int i = 0; i < imus; ++i) check(p.attach(imu_slot(i), imu_device_id(i)));
    if (gloves) {
      for (const bool left : {true, false})
        check(p.attach(glove_slot(left), glove_device_id(left)));
    }
  }

  /// Every packet with t0 ≤ t_ns < t1, ordered by time (ties: IMUs in
  /// order, then the gloves). Glove reports are offset by 3 ms so the two
  /// kinds do not always coincide.
  std::vector<Packet> packets(std::int64_t t0, std::int64_t t1) const {
    const xbus::OutputConfiguration output = shipped_profile("xsens-mti-usb").xbus->output;
    std::vector<std::pair<int, Packet>> all;  // (tie order, packet)
    for (int i = 0; i < imus; ++i) {
      std::uint32_t counter = 0;
      for (std::int64_t t = t0; t < t1; t += imu_period_ns) {
        all.emplace_back(i, xbus_packet(imu_device_id(i), synthetic_imu(i, t, counter++), output));
      }
    }
    if (gloves) {
      for (const bool left : {true, false}) {
        const Glove5dtModel model{left ? Hand::left : Hand::right, 14, Glove5dtLink::wired};
        for (std::int64_t k = 0;; ++k) {
          const std::int64_t t =
              t0 + 3'000'000 +
              static_cast<std::int64_t>(std::llround(double(k) * 1e9 / glove_rate_hz));
          if (t >= t1) break;
          all.emplace_back(left ? 6 : 7, glove_packet(glove_device_id(left), model,
                                                      synthetic_glove(model.hand, t, bend(t))));
        }
      }
    }
    std::stable_sort(all.begin(), all.end(), [](const auto& a, const auto& b) {
      return a.second.t_ns != b.second.t_ns ? a.second.t_ns < b.second.t_ns : a.first < b.first;
    });
    std::vector<Packet> out;
    out.reserve(all.size());
    for (auto& [order, p] : all) out.push_back(std::move(p));
    return out;
  }
};

}  // namespace demtrack::pipeline_test
