// Pipeline: the output tick rule, determinism however packets are fed,
// slot renaming, attach/detach/re-attach, unknown devices, garbage and
// late packets, and a calibration plan stepping on the ticks.
#include "devices/pipeline/pipeline.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <random>

#include "devices/pipeline/pipeline_clock.hpp"
#include "tests/devices/pipeline_test_support.hpp"

namespace demtrack {
namespace {

using namespace pipeline_test;

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kT0 = 5'000'000'000 + 400'000;  // not a multiple of the period

/// Records every frame and counts the ones with a non-finite double.
struct FrameLog {
  std::vector<FrameRecord> frames;
  std::size_t non_finite = 0;
  Pipeline::FrameCallback callback() {
    return [this](const fusion::Frame& f) {
      if (!frame_is_finite(f)) ++non_finite;
      frames.push_back(FrameRecord::of(f));
    };
  }
};

std::unique_ptr<Pipeline> make(const PipelineConfig& c) {
  std::string error;
  auto p = Pipeline::create(c, error);
  EXPECT_TRUE(p) << error;
  return p;
}

fusion::CalibrationPlan short_plan() {
  fusion::CalibrationPlan plan;
  fusion::CalibrationStep pose;
  pose.kind = fusion::CalibrationStepKind::body_n_pose;
  pose.duration_s = 0.2;
  plan.steps.push_back(pose);
  fusion::CalibrationStep open;
  open.kind = fusion::CalibrationStepKind::hand_pose;
  open.hand_pose = fusion::HandCalibrationPose::open;
  open.duration_s = 0.1;
  plan.steps.push_back(open);
  fusion::CalibrationStep fist = open;
  fist.hand_pose = fusion::HandCalibrationPose::fist;
  plan.steps.push_back(fist);
  return plan;
}

TEST(Pipeline, TicksAreEveryMultipleOfThePeriodExactlyOnce) {
  const Station st;
  auto p = make(st.config());
  st.attach(*p);
  const std::vector<Packet> packets = st.packets(kT0, kT0 + 100 * kMs);
  std::vector<std::int64_t> ticks;
  for (const Packet& pk : packets) {
    const std::size_t before = ticks.size();
    p->push(pk, [&](const fusion::Frame& f) { ticks.push_back(f.t_ns); });
    // Emitted by this push: only ticks before the packet; afterwards none
    // before it is pending.
    for (std::size_t i = before; i < ticks.size(); ++i) ASSERT_LT(ticks[i], pk.t_ns);
    if (!ticks.empty()) {
      EXPECT_GE(ticks.back() + kMs, pk.t_ns);
    }
  }
  const std::int64_t end = kT0 + 130 * kMs + 7;
  p->advance_to(end, [&](const fusion::Frame& f) { ticks.push_back(f.t_ns); });

  // First tick: the first multiple at or after the first packet; last: the last ≤ end.
  std::vector<std::int64_t> expected;
  for (std::int64_t t = 5'001'000'000; t <= end; t += kMs) expected.push_back(t);
  EXPECT_EQ(ticks, expected);
  EXPECT_EQ(p->counters().frames, expected.size());
  EXPECT_EQ(p->counters().packets, packets.size());
  EXPECT_EQ(p->counters().late_packets, 0U);
  EXPECT_EQ(p->counters().unknown_device_packets, 0U);
}

TEST(Pipeline, AdvanceToFirstStartsTheClockThere) {
  const Station st;
  auto p = make(st.config());
  std::vector<std::int64_t> ticks;
  const auto rec = [&](const fusion::Frame& f) { ticks.push_back(f.t_ns); };
  p->advance_to(3 * kMs, rec);  // a multiple: emitted at once
  p->advance_to(3 * kMs, rec);  // not twice
  p->advance_to(6 * kMs - 1, rec);
  EXPECT_EQ(ticks, (std::vector<std::int64_t>{3 * kMs, 4 * kMs, 5 * kMs}));
}

TEST(Pipeline, OutputPeriodSetsTheTicks) {
  Station st;
  PipelineConfig c = st.config();
  c.output_period_ns = 20 * kMs;
  auto p = make(c);
  std::vector<std::int64_t> ticks;
  p->advance_to(kT0, nullptr);  // first tick kT0 rounded up; nothing to call
  p->advance_to(kT0 + 100 * kMs, [&](const fusion::Frame& f) { ticks.push_back(f.t_ns); });
  EXPECT_EQ(ticks, (std::vector<std::int64_t>{5'020'000'000, 5'040'000'000, 5'060'000'000,
                                              5'080'000'000, 5'100'000'000}));
  EXPECT_EQ(p->counters().frames, 5U);
}

TEST(Pipeline, OutputDelayHoldsEachTickUntilPacketsThatLateArrive) {
  Station st;
  PipelineConfig c = st.config();
  c.output_period_ns = 10 * kMs;
  c.output_delay_ns = 12 * kMs;
  auto p = make(c);
  st.attach(*p);
  std::vector<std::int64_t> ticks;
  const auto rec = [&](const fusion::Frame& f) { ticks.push_back(f.t_ns); };
  for (const Packet& pk : st.packets(kT0, kT0 + 100 * kMs)) {
    const std::size_t before = ticks.size();
    p->push(pk, rec);
    // Only ticks more than the delay before the packet, none pending that are.
    for (std::size_t i = before; i < ticks.size(); ++i) {
      ASSERT_LT(ticks[i], pk.t_ns - 12 * kMs);
    }
    if (!ticks.empty()) {
      EXPECT_GE(ticks.back() + 10 * kMs, pk.t_ns - 12 * kMs);
    }
  }
  ticks.clear();
  p->advance_to(kT0 + 150 * kMs, rec);  // due through 138.4 ms after kT0
  ASSERT_FALSE(ticks.empty());
  EXPECT_EQ(ticks.back(), 5'130'000'000);
  // A delay beyond a second is refused.
  c.output_delay_ns = 1'000'000'001;
  std::string error;
  EXPECT_FALSE(Pipeline::create(c, error));
  EXPECT_NE(error.find("output_delay_ns"), std::string::npos) << error;
}

// The same packets give bit-identical frames whether they come in one go
// or one by one with advance_to in between (replay at any speed), and
// with a calibration started at the same time in both.
TEST(Pipeline, SameFramesHoweverThePacketsAreFed) {
  const Station st;
  const std::vector<Packet> packets = st.packets(kT0, kT0 + 600 * kMs);
  const std::int64_t calib_at = kT0 + 30 * kMs;
  const std::int64_t end = kT0 + 600 * kMs;
  // 5 ms ticks keep the Debug build fast; the rule does not depend on the period.
  PipelineConfig config = st.config();
  config.output_period_ns = 5 * kMs;

  FrameLog bulk;
  {
    auto p = make(config);
    st.attach(*p);
    p->start_calibration(short_plan(), calib_at);
    for (const Packet& pk : packets) p->push(pk, bulk.callback());
    p->advance_to(end, bulk.callback());
  }
  FrameLog paced;
  {
    auto p = make(config);
    st.attach(*p);
    p->start_calibration(short_plan(), calib_at);
    std::mt19937_64 rng(7);
    for (std::size_t i = 0; i < packets.size(); ++i) {
      p->push(packets[i], paced.callback());
      // Advance to a random point before the next packet (never past it:
      // that would make the next packet late).
      if (i + 1 < packets.size() && packets[i + 1].t_ns > packets[i].t_ns) {
        const std::int64_t span = packets[i + 1].t_ns - packets[i].t_ns;
        p->advance_to(packets[i].t_ns + static_cast<std::int64_t>(rng() % span), paced.callback());
      }
    }
    p->advance_to(end, paced.callback());
    EXPECT_EQ(p->counters().late_packets, 0U);
  }
  ASSERT_EQ(bulk.frames.size(), 120U);
  ASSERT_EQ(paced.frames.size(), bulk.frames.size());
  for (std::size_t i = 0; i < bulk.frames.size(); ++i) {
    ASSERT_TRUE(bulk.frames[i] == paced.frames[i]) << "frame " << i << " differs";
  }
  EXPECT_EQ(bulk.non_finite, 0U);

  // Not trivially equal: after the N-pose the arm IMUs drive their joints
  // and the frames change over time.
  const FrameRecord& last = bulk.frames.back();
  const std::size_t fore = skel::joint(skel::BodyJoint::left_forearm);
  EXPECT_EQ(last.flags[2 * fore] & 0b11, 0b11);  // orientation valid and tracked
  EXPECT_FALSE(bulk.frames[60].values == bulk.frames[119].values);
}

TEST(Pipeline, SamplesReachTheFuserAndObserverUnderTheSlotName) {
  const Station st;
  auto p = make(st.config());
  st.attach(*p);
  struct Names final : SampleSink {
    std::map<std::string, int> imu, glove;
    void on_imu(const ImuSample& s) override { ++imu[s.device_id]; }
    void on_glove(const GloveSample& s) override { ++glove[s.device_id]; }
  } names;
  p->set_sample_observer(&names);
  const std::vector<Packet> packets = st.packets(kT0, kT0 + 100 * kMs);
  std::map<std::string, int> per_device;
  for (const Packet& pk : packets) {
    ++per_device[pk.device_id];
    p->push(pk, nullptr);
  }
  for (int i = 0; i < st.imus; ++i) {
    EXPECT_EQ(names.imu[st.imu_slot(i)], 10) << i;  // 100 ms at 100 Hz
    const PipelineDeviceStatus& s = p->devices()[static_cast<std::size_t>(i)];
    EXPECT_EQ(s.slot, st.imu_slot(i));
    EXPECT_EQ(s.device_id, st.imu_device_id(i));
    EXPECT_TRUE(s.attached);
    EXPECT_EQ(s.packets, 10U);
    EXPECT_EQ(s.samples, 10U);
    EXPECT_EQ(s.errors.total(), 0U);
    EXPECT_EQ(s.last_packet_ns, kT0 + 90 * kMs);
  }
  EXPECT_EQ(names.glove[Station::glove_slot(true)], per_device[Station::glove_device_id(true)]);
  EXPECT_EQ(names.glove[Station::glove_slot(false)], per_device[Station::glove_device_id(false)]);
  EXPECT_EQ(names.imu.size(), 6U);  // no sample under a device id
  EXPECT_EQ(names.glove.size(), 2U);
  const fusion::FuserCounters& fc = p->fuser().counters();
  EXPECT_EQ(fc.imu_samples, 60U);
  EXPECT_EQ(fc.unbound_samples, 0U);
  EXPECT_EQ(fc.rejected_samples, 0U);
  EXPECT_EQ(p->fuser().imu_track(3).newest_ns(), kT0 + 90 * kMs);
}

TEST(Pipeline, UnknownDevicesAreCountedAndDropped) {
  const Station st;
  auto p = make(st.config());
  st.attach(*p);
  const xbus::OutputConfiguration out = shipped_profile("xsens-mti-usb").xbus->output;
  p->push(xbus_packet("usb:9-9:stranger", synthetic_imu(0, kT0, 0), out), nullptr);
  p->push(xbus_packet(st.imu_device_id(0), synthetic_imu(0, kT0 + kMs, 0), out), nullptr);
  EXPECT_EQ(p->counters().packets, 2U);
  EXPECT_EQ(p->counters().unknown_device_packets, 1U);
  EXPECT_EQ(p->devices()[0].packets, 1U);
  EXPECT_EQ(p->fuser().counters().imu_samples, 1U);
  EXPECT_EQ(p->attach("no_such_slot", "usb:9-9:stranger"), "unknown slot 'no_such_slot'");
}

TEST(Pipeline, DetachAndReattachUnderAnotherIdKeepsTheBinding) {
  const Station st;
  auto p = make(st.config());
  st.attach(*p);
  const xbus::OutputConfiguration out = shipped_profile("xsens-mti-usb").xbus->output;
  const std::string first = st.imu_device_id(3);
  const std::string second = "usb:2-7:mti";  // re-plugged into another port
  p->push(xbus_packet(first, synthetic_imu(3, kT0, 0), out), nullptr);
  p->push(Packet{first,
                 Transport::usb,
                 PacketKind::usb_in,
                 kT0 + 1,
                 0,
                 0,
                 0,
                 0x81,
                 {0xFA, 0xFF, 0x36, 0x05, 0x01}},
          nullptr);  // a message cut short by the unplug
  p->detach(first);
  EXPECT_FALSE(p->devices()[3].attached);
  EXPECT_EQ(p->devices()[3].device_id, "");

  p->push(xbus_packet(first, synthetic_imu(3, kT0 + 10 * kMs, 1), out), nullptr);
  EXPECT_EQ(p->counters().unknown_device_packets, 1U);

  ASSERT_EQ(p->attach("imu3", second), std::nullopt);
  EXPECT_EQ(p->devices()[3].device_id, second);
  // The fresh decoder does not see the old partial message: the new one
  // decodes cleanly and lands in the same binding.
  p->push(xbus_packet(second, synthetic_imu(3, kT0 + 20 * kMs, 2), out), nullptr);
  EXPECT_EQ(p->fuser().imu_track(3).newest_ns(), kT0 + 20 * kMs);
  EXPECT_EQ(p->fuser().counters().unbound_samples, 0U);
  EXPECT_EQ(p->devices()[3].packets, 3U);  // counted across both devices
  EXPECT_EQ(p->devices()[3].samples, 2U);
}

TEST(Pipeline, AttachingADeviceElsewhereMovesIt) {
  const Station st;
  auto p = make(st.config());
  st.attach(*p);
  ASSERT_EQ(p->attach("imu1", st.imu_device_id(0)), std::nullopt);
  EXPECT_FALSE(p->devices()[0].attached);
  EXPECT_TRUE(p->devices()[1].attached);
  EXPECT_EQ(p->devices()[1].device_id, st.imu_device_id(0));
  // imu1's previous device is no longer attached anywhere.
  const xbus::OutputConfiguration out = shipped_profile("xsens-mti-usb").xbus->output;
  p->push(xbus_packet(st.imu_device_id(1), synthetic_imu(1, kT0, 0), out), nullptr);
  EXPECT_EQ(p->counters().unknown_device_packets, 1U);
  p->push(xbus_packet(st.imu_device_id(0), synthetic_imu(0, kT0, 0), out), nullptr);
  EXPECT_EQ(p->fuser().imu_track(1).newest_ns(), kT0);
  EXPECT_FALSE(p->fuser().imu_track(0).newest_ns());
}

TEST(Pipeline, DetachFlushesTheMtiCanPendingGroup) {
  PipelineConfig c;
  PipelineDevice d;
  d.slot = "can_imu";
  d.profile = shipped_profile("xsens-mti680-can");
  // Without a group list a sample is complete only when the next period
  // starts, or at flush: the last one before an unplug is in the decoder.
  const std::vector<MtiCanMessage> outputs = d.profile.mti_can->group;
  d.profile.mti_can->group.clear();
  c.devices.push_back(d);
  auto p = make(c);
  ASSERT_EQ(p->attach("can_imu", "can:can0:0x01"), std::nullopt);
  MtiCanEncoder enc(shipped_mti_layout(), outputs);
  for (int k = 0; k < 2; ++k) {
    ImuSample s = synthetic_imu(0, kT0 + std::int64_t{k} * 10 * kMs, static_cast<std::uint32_t>(k));
    s.device_id = "can:can0:0x01";
    std::vector<Packet> frames;
    ASSERT_EQ(enc.encode(s, frames), "");
    for (const Packet& f : frames) p->push(f, nullptr);
  }
  EXPECT_EQ(p->devices()[0].samples, 1U);  // the second group is still pending
  p->detach("can:can0:0x01");
  EXPECT_EQ(p->devices()[0].samples, 2U);
  EXPECT_EQ(p->fuser().imu_track(0).newest_ns(), kT0 + 10 * kMs);
  EXPECT_EQ(p->devices()[0].errors.total(), 0U);
}

TEST(Pipeline, HidSensorAttachedWithItsDescriptor) {
  PipelineConfig c;
  PipelineDevice d;
  d.slot = "hub";
  d.profile = shipped_profile("hid-sensor-imu");
  c.devices.push_back(d);
  auto p = make(c);
  const std::vector<std::uint8_t> descriptor = hid::sensor_hub_descriptor();
  ASSERT_EQ(p->attach("hub", "hid:0003:1234", descriptor), std::nullopt);
  auto layout = hid::HidSensorLayout::from_descriptor(descriptor);
  ASSERT_TRUE(layout.layout);
  struct Count final : SampleSink {
    int imu = 0;
    std::string id;
    void on_imu(const ImuSample& s) override { ++imu, id = s.device_id; }
    void on_glove(const GloveSample&) override {}
  } seen;
  p->set_sample_observer(&seen);
  std::size_t reports = 0;
  for (auto& bytes : layout.layout->encode(synthetic_imu(0, kT0, 0))) {
    p->push(Packet{"hid:0003:1234", Transport::hid, PacketKind::hid_input, kT0, 0, 0, 0, 0,
                   std::move(bytes)},
            nullptr);
    ++reports;
  }
  EXPECT_GE(reports, 3U);  // accelerometer, gyrometer, compass, orientation reports
  EXPECT_EQ(seen.imu, static_cast<int>(reports));
  EXPECT_EQ(seen.id, "hub");
  EXPECT_EQ(p->devices()[0].samples, reports);
  EXPECT_EQ(p->devices()[0].errors.total(), 0U);
}

TEST(Pipeline, DecodeErrorsAccumulateAcrossDecoders) {
  const Station st;
  auto p = make(st.config());
  st.attach(*p);
  const std::string id = Station::glove_device_id(false);
  Packet shortp{id, Transport::hid, PacketKind::hid_input, kT0, 0, 0, 0, 0, {1, 2, 3}};
  p->push(shortp, nullptr);
  p->push(shortp, nullptr);
  p->detach(id);
  ASSERT_EQ(p->attach("right_glove", "hid:5dt-right-0002"), std::nullopt);
  Packet longp{"hid:5dt-right-0002", Transport::hid, PacketKind::hid_input, kT0, 0, 0, 0, 0, {}};
  longp.bytes.assign(65, 0);
  p->push(longp, nullptr);
  const DecodeErrors& e = p->devices()[7].errors;
  EXPECT_EQ(e.total(), 3U);
  EXPECT_EQ(e[DecodeError::too_short], 2U);
  EXPECT_EQ(e[DecodeError::too_long], 1U);
  EXPECT_EQ(e.last_kind(), DecodeError::too_long);
  EXPECT_EQ(e.last_message(), "5DT report of 65 bytes, expected 64");
  EXPECT_EQ(p->devices()[7].samples, 0U);
}

// The MTData2 message of `s` with its quaternion's w replaced by a NaN:
// framing and checksum valid, so only the decoder's value check stops it.
xbus::Message xbus_with_nan(const ImuSample& s, const xbus::OutputConfiguration& out) {
  xbus::Message m = xbus_message(s, out);
  for (std::size_t i = 0; i + 3 <= m.data.size();) {
    const auto id = static_cast<std::uint16_t>(m.data[i] << 8 | m.data[i + 1]);
    const std::size_t n = m.data[i + 2];
    if ((id & xbus::kTypeMask) == static_cast<std::uint16_t>(xbus::DataType::quaternion)) {
      const std::uint8_t nan[4] = {0x7F, 0xC0, 0x00, 0x00};  // float32 quiet NaN, big-endian
      std::memcpy(&m.data[i + 3], nan, 4);
      return m;
    }
    i += 3 + n;
  }
  ADD_FAILURE() << "no quaternion in the output configuration";
  return m;
}

TEST(Pipeline, GarbageIsCountedAndNoFrameHasANaN) {
  const Station st;
  PipelineConfig config = st.config();
  config.output_period_ns = 10 * kMs;
  auto p = make(config);
  st.attach(*p);
  const xbus::OutputConfiguration out = shipped_profile("xsens-mti-usb").xbus->output;
  p->start_calibration(short_plan(), kT0 + 10 * kMs);
  const std::vector<Packet> clean = st.packets(kT0, kT0 + 800 * kMs);
  std::mt19937_64 rng(42);
  FrameLog log;
  std::uint64_t injected_nan = 0;
  for (const Packet& pk : clean) {
    p->push(pk, log.callback());
    Packet bad = pk;
    switch (rng() % 5) {
      case 0:  // random bytes of a random length
        bad.bytes.resize(rng() % 80);
        for (auto& b : bad.bytes) b = static_cast<std::uint8_t>(rng());
        break;
      case 1:  // truncated
        bad.bytes.resize(rng() % bad.bytes.size());
        break;
      case 2:  // one flipped bit
        bad.bytes[rng() % bad.bytes.size()] ^= static_cast<std::uint8_t>(1U << (rng() % 8));
        break;
      case 3:  // a NaN in a well-framed Xsens message
        if (pk.transport == Transport::usb) {
          bad =
              xbus_packet(pk.device_id, pk.t_ns, xbus_with_nan(synthetic_imu(0, pk.t_ns, 0), out));
          ++injected_nan;
        } else {
          for (std::size_t i = 0; i < 28; i += 2) bad.bytes[i] = 0x80;  // negative: out of range
        }
        break;
      default: continue;  // clean only
    }
    p->push(bad, log.callback());
  }
  p->advance_to(kT0 + 800 * kMs, log.callback());

  EXPECT_EQ(log.frames.size(), 80U);
  EXPECT_EQ(log.non_finite, 0U);
  std::uint64_t errors = 0, non_finite = 0;
  for (const PipelineDeviceStatus& s : p->devices()) {
    errors += s.errors.total();
    non_finite += s.errors[DecodeError::non_finite];
    EXPECT_GT(s.errors.total(), 0U) << s.slot;
  }
  EXPECT_GT(errors, clean.size() / 5);
  EXPECT_GT(injected_nan, 0U);
  // A NaN message right after a truncated one may be lost to the
  // resynchronisation (bad_framing) instead; never more than injected.
  EXPECT_GT(non_finite, 0U);
  EXPECT_LE(non_finite, injected_nan);
  // The clean stream kept the joints alive despite the garbage.
  const std::size_t fore = skel::joint(skel::BodyJoint::right_forearm);
  EXPECT_EQ(log.frames.back().flags[2 * fore] & 0b11, 0b11);
}

TEST(Pipeline, LatePacketsAreCountedAndStillDecoded) {
  const Station st;
  auto p = make(st.config());
  st.attach(*p);
  const xbus::OutputConfiguration out = shipped_profile("xsens-mti-usb").xbus->output;
  const std::string id = st.imu_device_id(2);
  p->push(xbus_packet(id, synthetic_imu(2, 100 * kMs, 0), out), nullptr);
  p->advance_to(150 * kMs, nullptr);
  EXPECT_EQ(p->counters().frames, 51U);  // 100 .. 150 ms
  p->push(xbus_packet(id, synthetic_imu(2, 120 * kMs, 1), out), nullptr);
  EXPECT_EQ(p->counters().late_packets, 1U);
  // At the last emitted tick: that frame did not see it either.
  p->push(xbus_packet(id, synthetic_imu(2, 150 * kMs, 2), out), nullptr);
  EXPECT_EQ(p->counters().late_packets, 2U);
  p->push(xbus_packet(id, synthetic_imu(2, 150 * kMs + 1, 3), out), nullptr);
  EXPECT_EQ(p->counters().late_packets, 2U);
  EXPECT_EQ(p->devices()[2].packets, 4U);
  EXPECT_EQ(p->devices()[2].samples, 4U);
  EXPECT_EQ(p->counters().frames, 51U);
}

TEST(Pipeline, ClockJumpsOverAHugeGap) {
  const Station st;
  auto p = make(st.config());
  p->advance_to(0, nullptr);
  p->advance_to(1'000'000'000'000'000, nullptr);  // ~11.6 days later: not 10^12 frames
  EXPECT_EQ(p->counters().clock_jumps, 1U);
  EXPECT_EQ(p->counters().frames, 2U);
}

TEST(Pipeline, CalibrationPlanStepsOnTheTicks) {
  Station st;
  const std::int64_t start = kT0 + 50 * kMs + 500'000;  // between ticks
  // Open hands during the 'open' step, fists during 'fist'.
  st.bend = [start](std::int64_t t) { return t < start + 300 * kMs ? 0.05 : 0.95; };
  PipelineConfig config = st.config();
  config.output_period_ns = 5 * kMs;
  auto p = make(config);
  st.attach(*p);
  EXPECT_EQ(p->calibration(), nullptr);
  p->start_calibration(short_plan(), start);
  ASSERT_NE(p->calibration(), nullptr);
  EXPECT_EQ(p->calibration()->start_ns(), start);

  std::vector<std::pair<std::int64_t, std::size_t>> steps;  // (tick, step after update)
  std::vector<bool> imu_calibrated;
  FrameLog log;
  const auto on_frame = [&](const fusion::Frame& f) {
    steps.emplace_back(f.t_ns, p->calibration()->step());
    imu_calibrated.push_back(p->fuser().body_calibration().imus[0].calibrated);
    if (!frame_is_finite(f)) ++log.non_finite;
  };
  for (const Packet& pk : st.packets(kT0, kT0 + 600 * kMs)) p->push(pk, on_frame);
  p->advance_to(kT0 + 600 * kMs, on_frame);

  ASSERT_FALSE(steps.empty());
  for (std::size_t i = 0; i < steps.size(); ++i) {
    const std::int64_t t = steps[i].first;
    const std::size_t expected = t < start + 200 * kMs   ? 0
                                 : t < start + 300 * kMs ? 1
                                 : t < start + 400 * kMs ? 2
                                                         : 3;
    ASSERT_EQ(steps[i].second, expected) << "tick " << t;
    // The N-pose is taken at the first tick at or after 80 % of its step.
    EXPECT_EQ(imu_calibrated[i], t >= start + 160 * kMs) << "tick " << t;
  }
  EXPECT_EQ(p->calibration()->status(), fusion::CalibrationStatus::done);
  EXPECT_TRUE(p->calibration()->messages().empty()) << p->calibration()->messages().front();
  EXPECT_TRUE(p->fuser().glove_calibration(skel::Side::left).calibrated());
  EXPECT_TRUE(p->fuser().glove_calibration(skel::Side::right).calibrated());
  EXPECT_EQ(log.non_finite, 0U);
}

}  // namespace
}  // namespace demtrack
