// `demtrack sim`: a simulated station recorded with ground truth, whose
// /frames are exactly what replaying its packets through the pipeline gives.
#include "daemon/cli/sim_command.hpp"

#include <gtest/gtest.h>

#include <map>
#include <optional>
#include <sstream>

#include "daemon/station/recording_sink.hpp"
#include "fusion/calibration_procedure.hpp"
#include "sim/mcap/mcap_reader.hpp"
#include "sim/recording/recorded_pipeline.hpp"
#include "sim/recording/recording.hpp"
#include "sim/recording/replay_source.hpp"
#include "tests/daemon/replay_commands_fixture.hpp"

namespace demtrack::daemon {
namespace {

struct SimCommand : test::RecordingFiles {};

std::map<std::string, std::vector<mcap::Message>> by_topic(const mcap::Reader& r) {
  std::map<std::string, std::vector<mcap::Message>> m;
  for (auto& msg : r.read_all()) m[r.channels().at(msg.channel_id).topic].push_back(msg);
  return m;
}

TEST_F(SimCommand, RecordsTruthAndFramesThatReplayBitIdentically) {
  SimCommandOptions o;
  o.output = path("sim.mcap");
  o.seed = 5;
  o.duration_s = 2;
  o.calibration = false;
  std::ostringstream out, err;
  ASSERT_EQ(run_sim_command(o, out, err), 0) << err.str();
  EXPECT_NE(out.str().find("frames"), std::string::npos) << out.str();

  const auto reader = mcap::Reader::open_file(o.output);
  ASSERT_TRUE(reader.ok()) << reader.first_error();
  const auto topics = by_topic(reader);
  ASSERT_TRUE(topics.count("/frames"));
  ASSERT_TRUE(topics.count("/ground_truth"));
  const auto& frames = topics.at("/frames");
  // 2 s at 100 Hz: the first tick is at or after the first packet.
  EXPECT_GE(frames.size(), 195U);
  EXPECT_LE(frames.size(), 201U);
  EXPECT_EQ(topics.at("/ground_truth").size(), frames.size());
  int packet_channels = 0;
  for (const auto& [topic, msgs] : topics) {
    if (topic.ends_with("/packets")) {
      ++packet_channels;
      EXPECT_GT(msgs.size(), 100U) << topic;
    }
  }
  EXPECT_EQ(packet_channels, 9);  // two gloves, three IMUs per arm, the chest

  // Replaying the recording's packets gives exactly the recorded frames.
  sim::ReplayOptions ro;
  ro.speed = 0;
  std::string error;
  auto src = sim::ReplaySource::open_file(o.output, ro, error);
  ASSERT_TRUE(src) << error;
  std::vector<mcap::FrameRecord> replayed;
  const skel::Skeleton skeleton = skel::Skeleton::from_measurements({});
  src->run([&](const fusion::Frame& f) { replayed.push_back(to_frame_record(f, skeleton)); });
  ASSERT_EQ(replayed.size(), frames.size());
  for (std::size_t i = 0; i < frames.size(); ++i) {
    const auto recorded = mcap::decode_frame(mcap::kProtobufEncoding, frames[i].data, error);
    ASSERT_TRUE(recorded) << error;
    ASSERT_EQ(*recorded, replayed[i]) << "frame " << i;
  }

  // The truth's joints are the skeleton's, with finite DEM poses.
  const auto truth =
      mcap::decode_frame(mcap::kProtobufEncoding, topics.at("/ground_truth").front().data, error);
  ASSERT_TRUE(truth) << error;
  ASSERT_EQ(truth->joints.size(), skel::kJointCount);
  EXPECT_EQ(truth->joints[0].name, skel::joint_name(0));
  for (const auto& j : truth->joints) {
    for (double v : j.pose) EXPECT_TRUE(std::isfinite(v)) << j.name;
  }
}

TEST_F(SimCommand, TruthFrameRebuildsTheTrueLocalRotations) {
  const skel::Skeleton s = skel::Skeleton::from_measurements({});
  sim::TruthFrame t;
  for (auto& j : t.joints) {
    j.local = Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
    j.omega_local = Eigen::Vector3d(0.1, -0.2, 0.3);
    j.world = dem::DualQuat{Eigen::Quaterniond::Identity(), Eigen::Quaterniond(0, 0, 0, 0)};
    j.omega_world = j.velocity = j.acceleration = Eigen::Vector3d::Zero();
  }
  const fusion::Frame f = truth_frame(t, s, 42);
  EXPECT_EQ(f.t_ns, 42);
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    const auto& js = f.joints[j];
    EXPECT_LT(js.local.real.angularDistance(t.joints[j].local), 1e-12);
    EXPECT_LT(
        (dem::translation(js.local) - s.info(static_cast<skel::JointIndex>(j)).rest_offset).norm(),
        1e-12);
    EXPECT_LT((dem::exp(js.pose).real.coeffs() - js.local.real.coeffs()).norm(), 1e-12);
    EXPECT_EQ(js.twist.ang, t.joints[j].omega_local);
    EXPECT_EQ(js.flags.source, fusion::PoseSource::exact);
  }
}

TEST_F(SimCommand, RejectsBadArguments) {
  std::ostringstream out, err;
  SimCommandOptions o;
  EXPECT_EQ(run_sim_command(o, out, err), 1);
  EXPECT_NE(err.str().find("-o OUT.mcap is required"), std::string::npos) << err.str();
  o.output = path("x.mcap");
  o.duration_s = 0;
  std::ostringstream e2;
  EXPECT_EQ(run_sim_command(o, out, e2), 1);
  EXPECT_NE(e2.str().find("--duration must be"), std::string::npos) << e2.str();
  o.duration_s = 1;
  o.rate_hz = 5000;
  std::ostringstream e3;
  EXPECT_EQ(run_sim_command(o, out, e3), 1);
  EXPECT_NE(e3.str().find("--rate must be"), std::string::npos) << e3.str();
  o.rate_hz = 100;
  o.output = path("no/such/dir/x.mcap");
  std::ostringstream e4;
  EXPECT_EQ(run_sim_command(o, out, e4), 1);
  EXPECT_NE(e4.str().find("no/such/dir/x.mcap"), std::string::npos) << e4.str();
  o.output = path("x.mcap");
  o.plan = "fast";
  std::ostringstream e5;
  EXPECT_EQ(run_sim_command(o, out, e5), 1);
  EXPECT_NE(e5.str().find("--plan 'fast': expected standard, two-pose or full"), std::string::npos)
      << e5.str();
}

// --plan: the trainee performs the named plan, and the recording's /events
// says which, so replay and `demtrack accuracy` find where it ends.
TEST_F(SimCommand, PerformsTheNamedCalibrationPlan) {
  for (const std::string name : {"standard", "full"}) {
    SimCommandOptions o;
    o.output = path("plan-" + name + ".mcap");
    o.duration_s = 1;
    o.plan = name;
    std::ostringstream out, err;
    ASSERT_EQ(run_sim_command(o, out, err), 0) << err.str();
    const auto reader = mcap::Reader::open_file(o.output);
    ASSERT_TRUE(reader.ok()) << reader.first_error();
    std::vector<std::string> plans;
    std::optional<std::uint64_t> first_frame_ns;
    std::uint64_t last_frame_ns = 0;
    for (const auto& m : reader.read_all()) {
      const std::string& topic = reader.channels().at(m.channel_id).topic;
      std::string why;
      if (topic == "/events") {
        if (const auto plan = sim::calibration_event_plan(mcap::kProtobufEncoding, m.data, why))
          plans.push_back(plan->name);
      } else if (topic == "/frames") {
        if (!first_frame_ns) first_frame_ns = m.log_time;
        last_frame_ns = m.log_time;
      }
    }
    ASSERT_EQ(plans.size(), 1U) << name;
    EXPECT_EQ(plans[0], name);
    // The session (1 s) follows the whole plan.
    const auto plan = fusion::CalibrationPlan::named(name);
    ASSERT_TRUE(plan && first_frame_ns);
    EXPECT_GT(static_cast<double>(last_frame_ns - *first_frame_ns) * 1e-9, plan->duration_s())
        << name;
  }
}

}  // namespace
}  // namespace demtrack::daemon
