// One Agent in every output: a frame fused for a configured body stands
// its hips at that body's standing height (skel::standing_hips_height,
// the hips are not position-tracked), and every output — VMC, the DEM
// stream, DDS rt/tf, the recording's /tf and /agent/root_pose, BVH and the
// page — takes the hips from the frame, so each shows them that high above
// the floor instead of at the world origin.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "client/demtrack_client.hpp"
#include "daemon/outputs/dem_stream/dem_stream_sink.hpp"
#include "daemon/outputs/vmc/vmc_encoder.hpp"
#include "daemon/station/recording_sink.hpp"
#include "daemon/view/view_messages.hpp"
#include "fusion/dem.hpp"
#include "fusion/fuser.hpp"
#include "sim/bvh/bvh_export.hpp"
#include "sim/recording/recording.hpp"
#include "tests/daemon/liblo_osc_reader.hpp"
#ifdef DEMTRACK_HAVE_CYCLONEDDS
#include "daemon/outputs/dds/ros2_frame_messages.hpp"
#endif

namespace demtrack::daemon {
namespace {

constexpr double kHeight = 1.62;  // m, not the default body's
constexpr double kTolerance = 1e-6;

class HipsHeight : public ::testing::Test {
 protected:
  HipsHeight() {
    fusion::FuserConfig config;
    config.body.height = kHeight;
    fuser_ = std::make_unique<fusion::Fuser>(config);
    frame_ = fuser_->frame_at(1'000'000'000);
    expected_ = skel::standing_hips_height(config.body);
  }
  const skel::Skeleton& skeleton() const { return fuser_->skeleton(); }

  std::unique_ptr<fusion::Fuser> fuser_;
  fusion::Frame frame_;
  double expected_ = 0;
};

TEST_F(HipsHeight, IsTheBodysStandingHeightInTheFusedFrame) {
  EXPECT_NEAR(expected_, 0.530 * kHeight, 1e-12);
  const auto& hips = frame_.joints[skel::joint(skel::BodyJoint::hips)];
  EXPECT_NEAR(dem::translation(hips.world).z(), expected_, kTolerance);
  EXPECT_NEAR(dem::translation(hips.world).head<2>().norm(), 0.0, kTolerance);
  // The hips' local pose is its world pose (its parent is the world).
  EXPECT_NEAR(dem::translation(hips.local).z(), expected_, kTolerance);
  // Every other joint keeps its place relative to the hips.
  const auto& chest = frame_.joints[skel::joint(skel::BodyJoint::chest)];
  EXPECT_GT(dem::translation(chest.world).z(), expected_);
}

TEST_F(HipsHeight, VmcSendsTheHipsBoneThereWithTheRootOnTheFloor) {
  vmc::Encoder encoder(VmcOptions::Mode::performer, skeleton());
  encoder.encode(frame_, 1.0, vmc::CalibrationState::calibrated);
  bool hips = false;
  bool root = false;
  for (std::size_t i = 0; i < encoder.datagram_count(); ++i) {
    const test::LoReadResult r = test::liblo_read(encoder.datagram(i));
    ASSERT_TRUE(r.packet) << r.error;
    for (const test::LoMessage& m : r.packet->messages) {
      auto v = [&](std::size_t k) { return static_cast<double>(std::get<float>(m.args[k])); };
      if (m.address == "/VMC/Ext/Root/Pos") {
        root = true;  // the avatar's own origin: the floor below the hips
        EXPECT_EQ(v(2), 0.0);
      } else if (m.address == "/VMC/Ext/Bone/Pos" && std::get<std::string>(m.args[0]) == "Hips") {
        hips = true;  // Unity: +y up
        EXPECT_NEAR(v(2), expected_, 1e-6);
        EXPECT_NEAR(v(1), 0.0, 1e-6);
        EXPECT_NEAR(v(3), 0.0, 1e-6);
      }
    }
  }
  EXPECT_TRUE(hips);
  EXPECT_TRUE(root);
}

TEST_F(HipsHeight, DemStreamSendsItAsTheHipsWorldPositionAndLocalPose) {
  client::Frame out;
  to_stream_frame(frame_, out);
  std::vector<std::uint8_t> bytes;
  std::vector<std::size_t> ends;
  client::encode(out, client::kMaxUdpDatagram, bytes, ends);
  client::Reassembler r;
  bool done = false;
  std::size_t begin = 0;
  for (const std::size_t end : ends) {
    done = r.feed(bytes.data() + begin, end - begin);
    begin = end;
  }
  ASSERT_TRUE(done) << r.stats().last_error;
  const client::JointRecord& hips = r.frame().joints.at(0);
  ASSERT_EQ(hips.index, 0);
  EXPECT_NEAR(hips.world_position[2], expected_, kTolerance);
  dem::Dem e;
  e.rot = Eigen::Vector3d(hips.pose[0], hips.pose[1], hips.pose[2]);
  e.lin = Eigen::Vector3d(hips.pose[3], hips.pose[4], hips.pose[5]);
  EXPECT_NEAR(dem::translation(dem::exp(e)).z(), expected_, kTolerance);
}

TEST_F(HipsHeight, RecordingsTfAndRootPoseHaveTheWorldToHipsTransformThere) {
  const std::vector<mcap::Transform> tf = frame_transforms(frame_, skeleton());
  ASSERT_FALSE(tf.empty());
  // /agent/root_pose records the first of these (recording_sink.cpp).
  EXPECT_EQ(tf.front().parent, "world");
  EXPECT_EQ(tf.front().child, "hips");
  EXPECT_NEAR(tf.front().translation_m.z(), expected_, kTolerance);
  // The bones from the hips start there too.
  for (const mcap::Bone& b : agent_bones(frame_, skeleton())) {
    EXPECT_GT(b.from_m.z(), expected_ - 0.2);
  }
}

TEST_F(HipsHeight, BvhHipsPositionChannelsSayIt) {
  const std::vector<sim::BvhPose> poses = {sim::bvh_pose(frame_)};
  std::ostringstream out;
  std::string error;
  ASSERT_TRUE(sim::write_bvh(out, skeleton(), poses, {}, error)) << error;
  const std::string text = out.str();
  const std::size_t motion = text.find("Frame Time:");
  ASSERT_NE(motion, std::string::npos);
  std::istringstream first(text.substr(text.find('\n', motion) + 1));
  double x = 0, y = 0, z = 0;
  first >> x >> y >> z;  // the hips' Xposition Yposition Zposition, Y up
  EXPECT_NEAR(y, expected_, 1e-5);
  EXPECT_NEAR(x, 0.0, 1e-5);
  EXPECT_NEAR(z, 0.0, 1e-5);
}

TEST_F(HipsHeight, BvhOfARecordingWithTheHipsAtTheOriginStandsThemUpToo) {
  // Recordings made before the frames carried the standing height.
  mcap::FrameRecord old;
  old.t_ns = 5;
  mcap::JointState hips;
  hips.name = "hips";
  old.joints.push_back(hips);
  std::string error;
  const auto pose = sim::bvh_pose(old, skeleton(), error);
  ASSERT_TRUE(pose) << error;
  EXPECT_NEAR(pose->hips_position.z(), expected_, kTolerance);
  // A recorded position is kept as it is.
  old.joints[0].pose = {0, 0, 0, 0.1, 0.2, 0.9};
  const auto kept = sim::bvh_pose(old, skeleton(), error);
  ASSERT_TRUE(kept) << error;
  EXPECT_NEAR(kept->hips_position.z(), 0.9, kTolerance);
}

TEST_F(HipsHeight, ThePageGetsTheSameHeightFromTheSceneAndTheFrames) {
  const auto scene = nlohmann::json::parse(encode_scene(skeleton()));
  const auto frame = nlohmann::json::parse(encode_frame(frame_));
  EXPECT_NEAR(scene["hips_height"].get<double>(), expected_, 1e-4);
  EXPECT_NEAR(frame["j"][0][2].get<double>(), expected_, 1e-4);
}

#ifdef DEMTRACK_HAVE_CYCLONEDDS
TEST_F(HipsHeight, DdsTfHasTheWorldToHipsTransformThere) {
  Ros2FrameMessages messages("station", skeleton());
  messages.fill(frame_, 0);
  const auto& tf = messages.tf();
  ASSERT_GT(tf.transforms._length, 0u);
  const auto& hips = tf.transforms._buffer[skel::joint(skel::BodyJoint::hips)];
  EXPECT_STREQ(hips.header.frame_id, "station/world");
  EXPECT_STREQ(hips.child_frame_id, "station/hips");
  EXPECT_NEAR(hips.transform.translation.z, expected_, kTolerance);
}
#endif

}  // namespace
}  // namespace demtrack::daemon
