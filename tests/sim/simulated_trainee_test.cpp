// The simulated trainee: the standard station's devices, their traffic
// through the real decoders, rates, ordering, determinism, fault
// injection, the calibration prelude, and bounded memory over long runs.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <memory>

#include "devices/glove_5dt/glove_5dt.hpp"
#include "devices/profiles/device_profile.hpp"
#include "devices/xbus/xbus_decoder.hpp"
#include "sim/trainee/simulated_trainee.hpp"
#include "tests/source_root.hpp"

namespace demtrack::sim {
namespace {

const std::string kRoot = demtrack::test::source_root();

constexpr std::int64_t kStart = 2'000'000'000;  // host ns of motion time 0
constexpr std::int64_t kMs = 1'000'000;

struct Collect final : SampleSink {
  std::vector<ImuSample> imu;
  std::vector<GloveSample> gloves;
  void on_imu(const ImuSample& s) override { imu.push_back(s); }
  void on_glove(const GloveSample& s) override { gloves.push_back(s); }
};

// One real decoder per device of the trainee, chosen by its kind.
struct Decoders {
  std::vector<std::unique_ptr<Decoder>> by_device;
  std::map<std::string, std::size_t> index;
  std::vector<Collect> sinks;

  explicit Decoders(const SimulatedTrainee& t) {
    for (std::size_t i = 0; i < t.devices().size(); ++i) {
      const SimDeviceSpec& d = t.devices()[i];
      index[d.device_id] = i;
      if (d.kind == SimDeviceKind::xsens_usb) {
        by_device.push_back(std::make_unique<XbusDecoder>());
      } else {
        by_device.push_back(std::make_unique<Glove5dtDecoder>(Glove5dtModel{
            d.hand, static_cast<std::uint8_t>(d.kind == SimDeviceKind::glove_5dt_14 ? 14 : 5),
            Glove5dtLink::wired}));
      }
    }
    sinks.resize(by_device.size());
  }
  void feed(const std::vector<Packet>& packets) {
    for (const Packet& p : packets) {
      const std::size_t i = index.at(p.device_id);
      by_device[i]->decode(p, sinks[i]);
    }
  }
};

TraineeConfig station(std::uint64_t seed) {
  TraineeConfig c = TraineeConfig::standard_station(seed);
  c.start_ns = kStart;
  return c;
}

std::vector<Packet> run(SimulatedTrainee& t, double seconds, std::int64_t step_ns) {
  std::vector<Packet> out;
  const std::int64_t end = kStart + static_cast<std::int64_t>(seconds * 1e9);
  for (std::int64_t now = kStart; now <= end; now += step_ns) t.advance(now, out);
  return out;
}

TEST(SimulatedTrainee, StandardStationDevices) {
  const SimulatedTrainee t(station(1));
  const auto& d = t.devices();
  ASSERT_EQ(d.size(), 8U);
  const std::vector<std::string> slots{"left_glove",    "right_glove", "left_upper_arm",
                                       "left_forearm",  "left_hand",   "right_upper_arm",
                                       "right_forearm", "right_hand"};
  for (std::size_t i = 0; i < d.size(); ++i) EXPECT_EQ(d[i].slot, slots[i]);
  EXPECT_EQ(d[0].kind, SimDeviceKind::glove_5dt_14);
  EXPECT_EQ(d[0].hand, Hand::left);
  EXPECT_EQ(d[0].profile, "5dt-ultra-14-left");
  EXPECT_EQ(d[1].profile, "5dt-ultra-14-right");
  // The wired PIDs of the left and right 14-sensor gloves (PROTOCOLS.md §1).
  EXPECT_EQ(d[0].device_id, "hid:5d70:0001:sn=SIM-left_glove:if0");
  EXPECT_EQ(d[1].device_id, "hid:5d70:0000:sn=SIM-right_glove:if0");
  for (std::size_t i = 2; i < 8; ++i) {
    EXPECT_EQ(d[i].kind, SimDeviceKind::xsens_usb);
    EXPECT_EQ(d[i].profile, "xsens-mti-usb");
    EXPECT_EQ(d[i].segment, d[i].slot);
    EXPECT_EQ(d[i].device_id, "usb:2639:0003:sn=SIM-" + d[i].slot);
    EXPECT_EQ(*d[i].rate_hz, 100.0);
    EXPECT_TRUE(t.report_descriptor(i).empty());
  }
  EXPECT_EQ(*d[0].rate_hz, 75.0);
}

TEST(SimulatedTrainee, KindNamesRoundTrip) {
  for (const auto k :
       {SimDeviceKind::glove_5dt_14, SimDeviceKind::glove_5dt_5, SimDeviceKind::xsens_usb,
        SimDeviceKind::xsens_can, SimDeviceKind::hid_sensor}) {
    EXPECT_EQ(sim_device_kind_from_string(to_string(k)), k);
  }
  EXPECT_FALSE(sim_device_kind_from_string("xsens"));
}

TEST(SimulatedTrainee, PacketsOrderedTimedAndNumbered) {
  SimulatedTrainee t(station(2));
  std::vector<Packet> all;
  std::int64_t previous = kStart;
  for (std::int64_t now = kStart + 7 * kMs; now < kStart + 3'000 * kMs; now += 7 * kMs) {
    std::vector<Packet> out;
    t.advance(now, out);
    for (const Packet& p : out) {
      EXPECT_LE(p.t_ns, now);
      EXPECT_GT(p.t_ns, previous);  // nothing produced twice or late
    }
    for (std::size_t i = 1; i < out.size(); ++i) EXPECT_LE(out[i - 1].t_ns, out[i].t_ns);
    previous = now;
    all.insert(all.end(), out.begin(), out.end());
  }
  std::map<std::string, std::uint64_t> next_seq;
  for (const Packet& p : all) EXPECT_EQ(p.seq, next_seq[p.device_id]++) << p.device_id;
  EXPECT_EQ(next_seq.size(), 8U);
}

TEST(SimulatedTrainee, TrafficDecodesAtTheRightRates) {
  SimulatedTrainee t(station(3));
  Decoders dec(t);
  dec.feed(run(t, 4.0, 10 * kMs));
  for (std::size_t i = 0; i < dec.by_device.size(); ++i) {
    EXPECT_EQ(dec.by_device[i]->errors().total(), 0U)
        << t.devices()[i].slot << ": " << dec.by_device[i]->errors().last_message();
  }
  for (std::size_t i = 0; i < 2; ++i) {
    const auto& g = dec.sinks[i].gloves;
    // 75 Hz for 4 s, less the model's 0.1 % dropouts.
    EXPECT_GE(g.size(), 293U);
    EXPECT_LE(g.size(), 301U);
    for (const GloveSample& s : g) {
      EXPECT_EQ(s.present.count(), 14U);
      EXPECT_EQ(s.hand, t.devices()[i].hand);
    }
  }
  for (std::size_t i = 2; i < 8; ++i) {
    const auto& imu = dec.sinks[i].imu;
    EXPECT_GE(imu.size(), 392U);  // 100 Hz for 4 s, 0.2 % dropouts
    EXPECT_LE(imu.size(), 401U);
    ASSERT_FALSE(imu.empty());
    EXPECT_EQ(*imu.front().counter, 0U);  // device powered up at the start
    for (std::size_t k = 1; k < imu.size(); ++k) {
      const std::uint32_t dc = *imu[k].counter - *imu[k - 1].counter;
      EXPECT_GE(dc, 1U);
      EXPECT_LE(dc, 3U);  // a gap is a dropped sample
      // Device clock: 100 µs ticks, 10 ms per sample (± jitter and drift).
      const double dt = static_cast<double>(*imu[k].device_ns - *imu[k - 1].device_ns) / dc;
      EXPECT_NEAR(dt, 10e6, 0.5e6);
    }
    for (const ImuSample& s : imu) {
      // Receive time: the sample's true time plus 0.3–1.5 ms (the
      // truth at host time says what the sensor saw).
      ASSERT_TRUE(s.gyro && s.accel && s.mag && s.orientation);
      EXPECT_TRUE(s.gyro->allFinite() && s.accel->allFinite());
    }
  }
}

TEST(SimulatedTrainee, ImuReadingsFollowTheTruth) {
  SimulatedTrainee t(station(4));
  Decoders dec(t);
  dec.feed(run(t, 8.0, 50 * kMs));
  const std::map<std::string, skel::JointIndex> segment{
      {"left_upper_arm", skel::joint(skel::BodyJoint::left_upper_arm)},
      {"left_forearm", skel::joint(skel::BodyJoint::left_forearm)},
      {"left_hand", skel::joint(skel::Side::left, skel::HandJoint::wrist)},
      {"right_upper_arm", skel::joint(skel::BodyJoint::right_upper_arm)},
      {"right_forearm", skel::joint(skel::BodyJoint::right_forearm)},
      {"right_hand", skel::joint(skel::Side::right, skel::HandJoint::wrist)}};
  for (std::size_t i = 2; i < 8; ++i) {
    const skel::JointIndex j = segment.at(t.devices()[i].slot);
    const auto& imu = dec.sinks[i].imu;
    double max_rate = 0, gyro_err = 0, tilt_err = 0;
    int n = 0;
    for (std::size_t k = 0; k < imu.size(); k += 3) {
      const ImuSample& s = imu[k];
      // The sample was taken 0.3–1.5 ms before it was received.
      const TruthFrame truth = t.truth(s.host_ns - 900'000);
      const JointTruth& jt = truth.joints[j];
      // |ω| does not depend on the sensor's mounting.
      gyro_err = std::max(gyro_err, std::abs(s.gyro->norm() - jt.omega_world.norm()));
      max_rate = std::max(max_rate, jt.omega_world.norm());
      // Nearly still: the device orientation's "up", seen in the sensor
      // frame, is where the accelerometer feels gravity.
      if (std::abs(s.accel->norm() - kGravity) < 0.05 && s.gyro->norm() < 0.1) {
        const Eigen::Vector3d up_sensor = s.orientation->conjugate() * Eigen::Vector3d::UnitZ();
        tilt_err += std::acos(std::clamp(up_sensor.dot(s.accel->normalized()), -1.0, 1.0));
        ++n;
      }
    }
    EXPECT_GT(max_rate, 0.2) << "the segment moves";
    // Bias (≈0.5 °/s 1σ per axis), noise, scale errors and 0.6 ms timing.
    EXPECT_LT(gyro_err, 0.2) << t.devices()[i].slot;
    ASSERT_GE(n, 3) << t.devices()[i].slot;
    EXPECT_LT(tilt_err / n, 0.05) << t.devices()[i].slot;  // a wrong frame would be ~1 rad
  }
}

TEST(SimulatedTrainee, SameSeedSameBytesAnyStepping) {
  SimulatedTrainee a(station(5)), b(station(5)), c(station(6));
  const std::vector<Packet> pa = run(a, 1.5, 10 * kMs);
  const std::vector<Packet> pb = run(b, 1.5, 3 * kMs);  // other advance() steps
  const std::vector<Packet> pc = run(c, 1.5, 10 * kMs);
  ASSERT_EQ(pa.size(), pb.size());
  for (std::size_t i = 0; i < pa.size(); ++i) {
    EXPECT_EQ(pa[i].device_id, pb[i].device_id);
    EXPECT_EQ(pa[i].t_ns, pb[i].t_ns);
    EXPECT_EQ(pa[i].seq, pb[i].seq);
    EXPECT_EQ(pa[i].bytes, pb[i].bytes);
    if (::testing::Test::HasFailure()) break;
  }
  std::size_t same = 0;
  for (std::size_t i = 0; i < std::min(pa.size(), pc.size()); ++i) {
    same += pa[i].bytes == pc[i].bytes && pa[i].t_ns == pc[i].t_ns;
  }
  EXPECT_LT(same, pa.size() / 100);
}

TEST(SimulatedTrainee, UnplugAndReplugRestartsCountersAndSequence) {
  SimulatedTrainee t(station(7));
  Decoders dec(t);
  const std::size_t dev = 3;  // left_forearm
  const std::string id = t.devices()[dev].device_id;
  dec.feed(run(t, 2.0, 10 * kMs));
  t.set_plugged(dev, false);
  std::vector<Packet> gap;
  for (std::int64_t now = kStart + 2'010 * kMs; now <= kStart + 3'000 * kMs; now += 10 * kMs) {
    t.advance(now, gap);
  }
  for (const Packet& p : gap) EXPECT_NE(p.device_id, id);
  EXPECT_FALSE(gap.empty());  // the others keep going
  const std::size_t before = dec.sinks[dev].imu.size();
  t.set_plugged(dev, true);
  std::vector<Packet> after;
  for (std::int64_t now = kStart + 3'010 * kMs; now <= kStart + 4'000 * kMs; now += 10 * kMs) {
    t.advance(now, after);
  }
  bool first = true;
  for (const Packet& p : after) {
    if (p.device_id != id) continue;
    if (first) {
      EXPECT_EQ(p.seq, 0U);
    }
    first = false;
  }
  EXPECT_FALSE(first);
  static_cast<XbusDecoder&>(*dec.by_device[dev]).reset();  // what a reconnect does
  dec.feed(after);
  const auto& imu = dec.sinks[dev].imu;
  ASSERT_GT(imu.size(), before + 90);
  EXPECT_LE(*imu[before].counter, 2U);  // counts again from power-up (0 unless dropped)
  EXPECT_LT(*imu[before].device_ns, 30'000'000);
  EXPECT_GE(imu[before].host_ns, kStart + 3'000 * kMs);
}

TEST(SimulatedTrainee, StallSilencesButKeepsTheDeviceCounting) {
  SimulatedTrainee t(station(8));
  Decoders dec(t);
  const std::size_t dev = 6;  // right_forearm
  const std::string id = t.devices()[dev].device_id;
  dec.feed(run(t, 1.0, 10 * kMs));
  const std::uint32_t last_counter = *dec.sinks[dev].imu.back().counter;
  t.set_stalled(dev, true);
  std::vector<Packet> out;
  for (std::int64_t now = kStart + 1'010 * kMs; now <= kStart + 2'000 * kMs; now += 10 * kMs) {
    t.advance(now, out);
  }
  for (const Packet& p : out) EXPECT_NE(p.device_id, id);
  dec.feed(out);
  t.set_stalled(dev, false);
  out.clear();
  std::uint64_t last_seq = 0;
  for (std::int64_t now = kStart + 2'010 * kMs; now <= kStart + 2'500 * kMs; now += 10 * kMs) {
    t.advance(now, out);
  }
  bool first = true;
  for (const Packet& p : out) {
    if (p.device_id != id) continue;
    if (first) {
      EXPECT_GT(p.seq, 90U);  // the link stayed up: numbering goes on
    }
    first = false;
    last_seq = p.seq;
  }
  EXPECT_GT(last_seq, 0U);
  const std::size_t before = dec.sinks[dev].imu.size();
  dec.feed(out);
  ASSERT_GT(dec.sinks[dev].imu.size(), before);
  // Samples taken during the stall were lost: the counter jumped ≈ 100.
  const std::uint32_t jump = *dec.sinks[dev].imu[before].counter - last_counter;
  EXPECT_GE(jump, 95U);
  EXPECT_LE(jump, 105U);
}

TEST(SimulatedTrainee, GarbageIsCountedByTheDecodersNeverFatal) {
  SimulatedTrainee t(station(9));
  Decoders dec(t);
  t.set_garbage(1, 0.3);  // right glove
  t.set_garbage(4, 0.3);  // left hand IMU
  dec.feed(run(t, 5.0, 10 * kMs));
  const auto& glove_err = dec.by_device[1]->errors();
  const auto& imu_err = dec.by_device[4]->errors();
  // The 5DT report has no checksum: only truncations (too_short) and flips
  // that push a value out of the 12-bit range are detectable.
  EXPECT_GT(glove_err[DecodeError::too_short], 20U);
  EXPECT_GT(glove_err.total(), glove_err[DecodeError::too_short]);
  EXPECT_GT(imu_err.total(), 40U);
  EXPECT_GT(imu_err[DecodeError::bad_checksum] + imu_err[DecodeError::bad_framing], 40U);
  // Most samples still get through.
  EXPECT_GT(dec.sinks[1].gloves.size(), 200U);
  EXPECT_GT(dec.sinks[4].imu.size(), 250U);
  EXPECT_LT(dec.sinks[4].imu.size(), 420U);
  for (const ImuSample& s : dec.sinks[4].imu) EXPECT_TRUE(s.gyro->allFinite());
  // The clean devices are untouched.
  EXPECT_EQ(dec.by_device[0]->errors().total(), 0U);
  EXPECT_EQ(dec.by_device[5]->errors().total(), 0U);
  EXPECT_THROW(t.set_garbage(8, 0.1), std::out_of_range);
}

TEST(SimulatedTrainee, CalibrationPreludeHoldsThePlanPoses) {
  TraineeConfig c = station(10);
  c.calibration = fusion::CalibrationPlan::standard();
  const SimulatedTrainee t(c);
  const fusion::CalibrationPlan& plan = *c.calibration;
  double start = 0;
  for (const fusion::CalibrationStep& step : plan.steps) {
    // The middle of the averaging window of each step.
    const double mid = start + 0.5 * (step.settle_fraction + step.end_fraction) * step.duration_s;
    const BodyAngles a = t.motion().angles(mid);
    if (step.kind == fusion::CalibrationStepKind::hand_pose) {
      const anat::HandAngles want = fusion::reference_hand(step.hand_pose);
      for (int h = 0; h < 2; ++h) {
        EXPECT_NEAR(a.hands[h].fingers[0].mcp_flexion, want.fingers[0].mcp_flexion, 1e-9);
        EXPECT_NEAR(a.hands[h].fingers[3].pip_flexion, want.fingers[3].pip_flexion, 1e-9);
        EXPECT_NEAR(a.hands[h].thumb.ip_flexion, want.thumb.ip_flexion, 1e-9);
      }
    } else if (step.kind == fusion::CalibrationStepKind::body_n_pose) {
      const anat::PostureAngles n = anat::n_pose();
      EXPECT_NEAR(a.arms[0].elevation, n.arms[0].elevation, 1e-9);
      EXPECT_NEAR(a.arms[1].elbow_flexion, n.arms[1].elbow_flexion, 1e-9);
    }
    start += step.duration_s;
  }
  // Truth at host time follows the same motion.
  const std::int64_t mid_ns = kStart + static_cast<std::int64_t>(2e9);
  const TruthFrame f = t.truth(mid_ns);
  EXPECT_NEAR(f.t, 2.0, 1e-9);
}

TEST(SimulatedTrainee, MotionStaysBoundedOverAnHour) {
  TraineeConfig c;
  c.seed = 11;
  c.session_s = 60;  // no devices: only the motion bookkeeping runs
  SimulatedTrainee t(c);
  std::vector<Packet> out;
  std::size_t most = 0;
  const auto* session = dynamic_cast<const Session*>(&t.motion());
  ASSERT_NE(session, nullptr);
  for (int s = 10; s <= 3600; s += 10) {
    const std::int64_t now = static_cast<std::int64_t>(s) * 1'000'000'000;
    t.advance(now, out);
    most = std::max(most, session->timeline().size());
    ASSERT_GT(t.motion().duration(), s);  // always ahead of the present
  }
  EXPECT_TRUE(out.empty());
  // Sessions of ≈ 60 s, 30 s kept behind, 5 s built ahead: never > 3.
  EXPECT_LE(most, 3U);
  EXPECT_GE(session->timeline().front().first, 3500.0 - 60.0 - 30.0);
  // The truth is still well defined an hour in.
  const TruthFrame f = t.truth(3'600'000'000'000);
  EXPECT_TRUE(f.joints[5].world.real.coeffs().allFinite());
}

SimDeviceSpec spec(std::string slot, SimDeviceKind kind, std::string profile = {},
                   Hand hand = Hand::right) {
  SimDeviceSpec d;
  d.slot = std::move(slot);
  d.kind = kind;
  d.profile = std::move(profile);
  d.hand = hand;
  return d;
}

TEST(SimulatedTrainee, RejectsSpecsThatCannotWork) {
  const auto make = [](SimDeviceSpec d) {
    TraineeConfig c;
    c.devices.push_back(std::move(d));
    return SimulatedTrainee(c);
  };
  SimDeviceSpec bad_segment = spec("x", SimDeviceKind::xsens_usb);
  bad_segment.segment = "tail";
  EXPECT_THROW(make(bad_segment), std::invalid_argument);
  EXPECT_THROW(make(spec("g", SimDeviceKind::glove_5dt_14, "xsens-mti-usb")),
               std::invalid_argument);
  EXPECT_THROW(make(spec("g", SimDeviceKind::glove_5dt_14, "5dt-ultra-14-left", Hand::right)),
               std::invalid_argument);
  try {
    make(spec("m", SimDeviceKind::xsens_usb, "no-such"));
    ADD_FAILURE() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'m'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("no-such"), std::string::npos) << e.what();
  }
}

TEST(SimulatedTrainee, OtherKindsDecodeWithTheirProfiles) {
  TraineeConfig c;
  c.start_ns = kStart;
  c.devices.push_back(spec("can", SimDeviceKind::xsens_can));
  c.devices.push_back(spec("hid", SimDeviceKind::hid_sensor));
  c.devices.push_back(spec("g5", SimDeviceKind::glove_5dt_5, {}, Hand::left));
  SimulatedTrainee t(c);
  EXPECT_EQ(t.devices()[0].device_id, "can:if=vcan-sim0");
  EXPECT_EQ(t.devices()[0].segment, "right_upper_arm");  // the profile's
  EXPECT_EQ(t.devices()[1].segment, "left_forearm");
  EXPECT_EQ(t.devices()[2].device_id, "hid:5d70:0011:sn=SIM-g5:if0");
  EXPECT_FALSE(t.report_descriptor(1).empty());
  std::map<std::string, std::size_t> packets;
  for (const Packet& p : run(t, 1.0, 10 * kMs)) ++packets[p.device_id];
  // CAN: six frames per sample; HID: four reports per sample; 5DT: one.
  EXPECT_NEAR(static_cast<double>(packets["can:if=vcan-sim0"]), 600, 20);
  EXPECT_NEAR(static_cast<double>(packets[t.devices()[1].device_id]), 400, 12);
  EXPECT_NEAR(static_cast<double>(packets[t.devices()[2].device_id]), 75, 2);
}

}  // namespace
}  // namespace demtrack::sim
