// Fuser cost per output tick for a full two-arm station: six IMUs (upper
// arm, forearm, hand per side, 100 Hz, 9D) and two 14-sensor gloves
// (75 Hz). The samples come from the simulator's sensor models on a
// calibration prelude plus a maintenance session, generated once before
// timing; the fuser is calibrated by the standard plan (untimed), then
// each timed iteration is one output tick: push what arrived since the
// previous tick, then frame_at(tick).
//
//   BM_FuserTick/1000    1 kHz output (≈ 0.6 IMU + 0.15 glove samples a tick)
//   BM_FuserTick/100     100 Hz output (the daemon's default; 6 + 1.5 samples a tick)
//   BM_FuserPushOnly     the same pushes without frames (so frame_at's share shows)
//   BM_FuserFrameOnly    frame_at at the same ticks with the pushes untimed
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <variant>
#include <vector>

#include "fusion/calibration_procedure.hpp"
#include "fusion/fuser.hpp"
#include "sim/devices/glove_model.hpp"
#include "sim/devices/imu_model.hpp"
#include "sim/motion/calibration_motion.hpp"
#include "sim/motion/motion_library.hpp"

namespace {

using namespace demtrack;
using skel::BodyJoint;
using skel::HandJoint;
using skel::joint;
using skel::Side;

constexpr double kSessionS = 30.0;
std::int64_t ns(double t) { return static_cast<std::int64_t>(std::llround(t * 1e9)); }

struct Data {
  fusion::FuserConfig config;
  fusion::CalibrationPlan plan = fusion::CalibrationPlan::standard();
  // Every sample in host time order (IMUs and gloves interleaved).
  std::vector<std::variant<ImuSample, GloveSample>> samples;
  std::int64_t end_ns = 0;
};

std::int64_t host_ns(const std::variant<ImuSample, GloveSample>& v) {
  return std::visit([](const auto& s) { return s.host_ns; }, v);
}

const Data& data() {
  static const Data d = [] {
    Data out;
    const skel::Skeleton skeleton = skel::Skeleton::from_measurements({});
    auto motion = sim::calibration_prelude(out.plan);
    motion->add(sim::make_session(5, kSessionS), 0.5);
    sim::Rng rng(2024);
    const std::pair<const char*, skel::JointIndex> placements[] = {
        {"imu-l-upper", joint(BodyJoint::left_upper_arm)},
        {"imu-l-fore", joint(BodyJoint::left_forearm)},
        {"imu-l-hand", joint(Side::left, HandJoint::wrist)},
        {"imu-r-upper", joint(BodyJoint::right_upper_arm)},
        {"imu-r-fore", joint(BodyJoint::right_forearm)},
        {"imu-r-hand", joint(Side::right, HandJoint::wrist)}};
    std::vector<sim::ImuModel> imus;
    for (const auto& [id, segment] : placements) {
      sim::ImuMount m;
      m.segment = segment;
      const Eigen::Vector3d axis(rng.normal(), rng.normal(), rng.normal());
      m.sensor_to_segment =
          Eigen::Quaterniond(Eigen::AngleAxisd(rng.uniform(0.0, 0.25), axis.normalized()));
      const auto& info = skeleton.info(segment);
      m.offset = info.bone_axis * (0.5 * info.bone_length) + Eigen::Vector3d(0, 0, 0.03);
      imus.emplace_back(m, sim::ImuErrors{}, rng.next());
      fusion::ImuBinding b;
      b.device_id = id;
      b.segment = segment;
      out.config.imus.push_back(b);
    }
    std::vector<sim::GloveModel> gloves;
    for (int side = 0; side < 2; ++side) {
      gloves.emplace_back(sim::glove_5dt_14_sensors(), sim::GloveErrors{}, rng.next());
      out.config.gloves.push_back({side == 0 ? "glove-l" : "glove-r", static_cast<Side>(side)});
    }
    const double end = motion->duration();
    for (std::size_t i = 0; i < imus.size(); ++i) {
      for (const sim::ImuReading& r : imus[i].advance(*motion, skeleton, end)) {
        ImuSample s;
        s.device_id = out.config.imus[i].device_id;
        s.host_ns = ns(r.t);
        s.gyro = r.gyro;
        s.accel = r.accel;
        s.mag = r.mag;
        out.samples.emplace_back(std::move(s));
      }
    }
    const double period = 1.0 / sim::GloveErrors{}.rate_hz;
    for (double t = 0; t < end; t += period) {
      const sim::BodyAngles a = motion->angles(t);
      for (std::size_t side = 0; side < 2; ++side) {
        const auto read = gloves[side].read(a.hands[side], a.arms[side]);
        if (!read) continue;
        GloveSample g;
        g.device_id = out.config.gloves[side].device_id;
        g.host_ns = ns(t);
        g.hand = static_cast<Hand>(side);
        for (std::size_t k = 0; k < kGloveSensorCount; ++k) {
          if (gloves[side].sensors().test(k))
            g.set(static_cast<GloveSensor>(k), (*read)[k], (*read)[k]);
        }
        out.samples.emplace_back(std::move(g));
      }
    }
    std::stable_sort(out.samples.begin(), out.samples.end(),
                     [](const auto& x, const auto& y) { return host_ns(x) < host_ns(y); });
    out.end_ns = ns(end);
    return out;
  }();
  return d;
}

// A calibrated fuser positioned at the end of the calibration plan.
struct Replay {
  fusion::Fuser fuser;
  std::size_t next = 0;
  std::int64_t t = 0;

  explicit Replay(const Data& d, std::int64_t period) : fuser(d.config) {
    fusion::CalibrationProcedure proc(d.plan, 0);
    const std::int64_t warm = ns(d.plan.duration_s() + 1.0);
    for (t = period; t < warm; t += period) {
      push_until(d, t);
      proc.update(fuser, t);
      fuser.frame_at(t);
    }
  }
  void push_until(const Data& d, std::int64_t until) {
    while (next < d.samples.size() && host_ns(d.samples[next]) <= until) {
      std::visit([this](const auto& s) { fuser.push(s); }, d.samples[next]);
      ++next;
    }
  }
  // Ticks left in the data after the warm-up.
  static std::int64_t ticks(const Data& d, std::int64_t period) {
    return (d.end_ns - ns(d.plan.duration_s() + 1.0)) / period - 1;
  }
};

void BM_FuserTick(benchmark::State& state) {
  const Data& d = data();
  const std::int64_t period = 1'000'000'000 / state.range(0);
  Replay r(d, period);
  for (auto _ : state) {
    r.push_until(d, r.t);
    benchmark::DoNotOptimize(r.fuser.frame_at(r.t));
    r.t += period;
  }
  state.counters["imu_samples"] = static_cast<double>(r.fuser.counters().imu_samples);
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

void BM_FuserPushOnly(benchmark::State& state) {
  const Data& d = data();
  constexpr std::int64_t period = 1'000'000;
  Replay r(d, period);
  for (auto _ : state) {
    r.push_until(d, r.t);
    r.t += period;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

void BM_FuserFrameOnly(benchmark::State& state) {
  const Data& d = data();
  constexpr std::int64_t period = 1'000'000;
  Replay r(d, period);
  for (auto _ : state) {
    state.PauseTiming();
    r.push_until(d, r.t);
    state.ResumeTiming();
    benchmark::DoNotOptimize(r.fuser.frame_at(r.t));
    r.t += period;
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

// Fixed iteration counts: each iteration consumes one tick of the
// generated data, so a run never outlasts it (and always times the same
// ticks, so repeated runs compare).
const std::int64_t kTicks1k = Replay::ticks(data(), 1'000'000);
const std::int64_t kTicks100 = Replay::ticks(data(), 10'000'000);

}  // namespace

BENCHMARK(BM_FuserTick)->Arg(1000)->Iterations(kTicks1k)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FuserTick)->Arg(100)->Iterations(kTicks100)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FuserPushOnly)->Iterations(kTicks1k)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_FuserFrameOnly)->Iterations(kTicks1k / 4)->Unit(benchmark::kMicrosecond);
