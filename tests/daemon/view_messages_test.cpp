// The live view's messages (daemon/view/view_messages.hpp): valid JSON of
// the documented shape, every joint's world pose and state, fixed bytes.
#include "daemon/view/view_messages.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

namespace demtrack::daemon {
namespace {

fusion::Frame sample_frame() {
  fusion::Frame f;
  f.t_ns = 12'345'678'900;
  f.seq = 42;
  for (std::size_t i = 0; i < f.joints.size(); ++i) {
    auto& j = f.joints[i];
    const Eigen::Quaterniond q(
        Eigen::AngleAxisd(0.1 * static_cast<double>(i), Eigen::Vector3d::UnitZ()));
    const Eigen::Vector3d t(0.01 * static_cast<double>(i), -0.5, 0.25);
    j.world = dem::from_rotation_translation(q, t);
    j.pose.rot = Eigen::Vector3d(0.1, -0.2, 0.3);
    j.rates.rot = Eigen::Vector3d(1.5, 0, -1.5);
    j.flags.orientation_valid = true;
    j.flags.source = fusion::PoseSource::interpolated;
  }
  f.joints[1].flags.source = fusion::PoseSource::held;
  f.joints[2].flags.source = fusion::PoseSource::decaying;
  f.joints[3].flags.source = fusion::PoseSource::invalid;
  f.joints[4].flags.limit_active = true;
  f.joints[5].flags.source = fusion::PoseSource::fixed;
  return f;
}

TEST(ViewMessages, FrameCarriesEveryJointsWorldPoseStateAndRates) {
  const fusion::Frame f = sample_frame();
  const std::string text = encode_frame(f);
  const auto j = nlohmann::json::parse(text);
  EXPECT_EQ(j["type"], "frame");
  EXPECT_DOUBLE_EQ(j["t"].get<double>(), 12.3457);
  EXPECT_EQ(j["seq"], 42);
  ASSERT_EQ(j["j"].size(), skel::kJointCount);
  for (std::size_t i = 0; i < skel::kJointCount; ++i) {
    const auto& a = j["j"][i];
    ASSERT_EQ(a.size(), 14U);
    const Eigen::Vector3d p = dem::translation(f.joints[i].world);
    EXPECT_NEAR(a[0].get<double>(), p.x(), 1e-4) << i;
    EXPECT_NEAR(a[1].get<double>(), p.y(), 1e-4) << i;
    EXPECT_NEAR(a[2].get<double>(), p.z(), 1e-4) << i;
    EXPECT_NEAR(a[5].get<double>(), f.joints[i].world.real.z(), 1e-5) << i;
    EXPECT_NEAR(a[6].get<double>(), f.joints[i].world.real.w(), 1e-5) << i;
    EXPECT_NEAR(a[10].get<double>(), 0.3, 1e-9);
    EXPECT_NEAR(a[11].get<double>(), 1.5, 1e-9);
  }
  EXPECT_EQ(j["j"][0][7], 0);  // tracked
  EXPECT_EQ(j["j"][1][7], 1);  // held
  EXPECT_EQ(j["j"][2][7], 2);  // decaying
  EXPECT_EQ(j["j"][3][7], 3);  // invalid
  EXPECT_EQ(j["j"][4][7], 4);  // limit active
  EXPECT_EQ(j["j"][5][7], 5);  // fixed
  EXPECT_EQ(encode_frame(f), text) << "the same frame gives the same bytes";
}

TEST(ViewMessages, NonFiniteValuesStillMakeJson) {
  fusion::Frame f;
  f.joints[0].rates.rot = Eigen::Vector3d(std::nan(""), INFINITY, -INFINITY);
  const auto j = nlohmann::json::parse(encode_frame(f));
  EXPECT_EQ(j["j"][0][11].get<double>(), 0.0);
  EXPECT_EQ(j["j"][0][12].get<double>(), 0.0);
}

TEST(ViewMessages, SceneNamesEveryJointWithItsParentAndTheStandingHipsHeight) {
  skel::BodyMeasurements m;
  m.height = 1.60;
  const skel::Skeleton skeleton = skel::Skeleton::from_measurements(m);
  const auto j = nlohmann::json::parse(encode_scene(skeleton));
  EXPECT_EQ(j["type"], "scene");
  EXPECT_DOUBLE_EQ(j["height"].get<double>(), 1.6);
  EXPECT_NEAR(j["hips_height"].get<double>(), 1.6 * 0.530, 1e-4);
  ASSERT_EQ(j["joints"].size(), skel::kJointCount);
  EXPECT_EQ(j["joints"][0]["name"], "hips");
  EXPECT_EQ(j["joints"][0]["parent"], -1);
  for (std::size_t i = 0; i < skel::kJointCount; ++i) {
    const auto& info = skeleton.joints()[i];
    EXPECT_EQ(j["joints"][i]["name"],
              std::string(skel::joint_name(static_cast<skel::JointIndex>(i))));
    if (info.parent != skel::kNoParent) {
      EXPECT_EQ(j["joints"][i]["parent"], info.parent);
    }
    EXPECT_NEAR(j["joints"][i]["rest"][2].get<double>(), info.rest_offset.z(), 1e-5);
  }
}

TEST(ViewMessages, StatusWrapsTheStatusDocument) {
  const auto j = nlohmann::json::parse(encode_status(R"({"frames":3})"));
  EXPECT_EQ(j["type"], "status");
  EXPECT_EQ(j["status"]["frames"], 3);
}

}  // namespace
}  // namespace demtrack::daemon
