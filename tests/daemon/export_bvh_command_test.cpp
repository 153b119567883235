// `demtrack export-bvh` on a recording's /frames: the BVH it writes reads
// back with the recorded joint angles, at the requested rate; a cut file
// exports what it holds with exit code 2; no frames is exit code 1.
#include "daemon/cli/export_bvh_command.hpp"

#include <gtest/gtest.h>

#include <sstream>

#include "sim/bvh/bvh_import.hpp"
#include "tests/daemon/replay_commands_fixture.hpp"

namespace demtrack::daemon {
namespace {

struct ExportBvhCommand : test::RecordingFiles {};

TEST_F(ExportBvhCommand, WritesTheRecordedMotion) {
  const std::string p = write_recording("m.mcap", 1.0);
  ExportBvhOptions o;
  o.input = p;
  o.output = path("m.bvh");
  o.rate_hz = 25;
  o.progress = true;
  std::ostringstream out, err;
  ASSERT_EQ(run_export_bvh(o, out, err), 0) << err.str();
  // The BVH's own frame count (26 at 25 Hz over 1 s), then what it came from.
  EXPECT_NE(out.str().find("26 frames over 1 s at 25 Hz (from 101 recorded frames)"),
            std::string::npos)
      << out.str();
  EXPECT_NE(err.str().find("] 100%  26/26 BVH frames"), std::string::npos) << err.str();

  sim::BvhError e;
  const auto f = sim::parse_bvh(read(o.output), e);
  ASSERT_TRUE(f) << e.to_string();
  EXPECT_EQ(f->frames, 26U);
  EXPECT_NEAR(f->frame_time, 0.04, 1e-9);
  // Read back: the elbow angle at frame k is kElbowRate · 0.04 k about our z.
  skel::BodyMeasurements body;
  body.height = 1.8;
  const skel::Skeleton s = skel::Skeleton::from_measurements(body);
  std::string error;
  const auto m = sim::BvhMotion::create(*f, sim::identity_joint_map(*f), s, {}, error);
  ASSERT_TRUE(m) << error;
  const skel::JointIndex elbow = skel::joint(skel::BodyJoint::right_forearm);
  for (std::size_t k = 0; k < 26; ++k) {
    const Eigen::Quaterniond want(
        Eigen::AngleAxisd(kElbowRate * 0.04 * static_cast<double>(k), Eigen::Vector3d::UnitZ()));
    EXPECT_LT(m->local(k, elbow).angularDistance(want), 1e-6) << k;
  }
  // The skeleton follows the recorded body height (1.8 m, not the default).
  const auto arm = f->find("right_forearm");
  ASSERT_GE(arm, 0);
  EXPECT_NEAR(f->joints[static_cast<std::size_t>(arm)].offset.norm(),
              s.info(elbow).rest_offset.norm(), 1e-6);
}

TEST_F(ExportBvhCommand, CutRecordingExportsWhatItHolds) {
  const std::string p = cut(write_recording("m.mcap", 1.0), 0.6, "cut.mcap");
  ExportBvhOptions o;
  o.input = p;
  o.output = path("cut.bvh");
  o.progress = false;
  std::ostringstream out, err;
  ASSERT_EQ(run_export_bvh(o, out, err), 2);
  EXPECT_NE(err.str().find("damaged recording, exported what was readable: truncated at offset"),
            std::string::npos)
      << err.str();
  sim::BvhError e;
  const auto f = sim::parse_bvh(read(o.output), e);
  ASSERT_TRUE(f) << e.to_string();
  EXPECT_GT(f->frames, 10U);
  EXPECT_LT(f->frames, 60U);
}

TEST_F(ExportBvhCommand, NoFramesIsExitOne) {
  std::ostringstream out, err;
  ExportBvhOptions o;
  o.input = path("none.mcap");
  o.output = path("x.bvh");
  EXPECT_EQ(run_export_bvh(o, out, err), 1);
  EXPECT_NE(err.str().find("none.mcap: io"), std::string::npos) << err.str();
  // A recording with packets only.
  {
    auto rec = mcap::Recorder::open_file(path("p.mcap"), {});
    Packet a;
    a.device_id = "d";
    a.t_ns = 5;
    rec->record_packet(a, 5);
    rec->close();
  }
  o.input = path("p.mcap");
  std::ostringstream e2;
  EXPECT_EQ(run_export_bvh(o, out, e2), 1);
  EXPECT_NE(e2.str().find("no readable frames on /frames"), std::string::npos) << e2.str();
}

}  // namespace
}  // namespace demtrack::daemon
