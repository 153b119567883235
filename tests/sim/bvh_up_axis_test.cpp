// A BVH's up axis and facing: the same motion written Z-up (as 3ds Max
// and Z-up pipelines export it), or facing backwards with both
// collarbones starting at one point on the spine, is retargeted onto the
// same joint rotations as the Y-up, forward-facing original.
#include "sim/bvh/bvh_up_axis.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <random>

#include "sim/bvh/bvh_joint_names.hpp"
#include "tests/sim/bvh_test_clips.hpp"

namespace demtrack::sim {
namespace {

using test::Role;

const skel::Skeleton& skeleton() {
  static const skel::Skeleton s = skel::Skeleton::from_measurements({});
  return s;
}

// CMU's names, arms out at rest, a seeded walk and arm swing, 60 fps.
BvhFile walking_clip() {
  const test::Naming names = {{Role::hips, "Hips"},        {Role::l_leg, "LHipJoint"},
                              {Role::r_leg, "RHipJoint"},  {Role::lower_back, "LowerBack"},
                              {Role::mid_back, "Spine"},   {Role::chest, "Spine1"},
                              {Role::neck, "Neck"},        {Role::l_collar, "LeftShoulder"},
                              {Role::l_upper, "LeftArm"},  {Role::l_fore, "LeftForeArm"},
                              {Role::l_hand, "LeftHand"},  {Role::r_collar, "RightShoulder"},
                              {Role::r_upper, "RightArm"}, {Role::r_fore, "RightForeArm"},
                              {Role::r_hand, "RightHand"}};
  constexpr double kFps = 60;
  const test::Clip clip = test::make_clip(
      names, test::Rest::t_pose, 121, 1 / kFps, [](std::size_t k, std::size_t j, std::size_t c) {
        const double t = static_cast<double>(k) / kFps;
        if (j == 0) return c == 2 ? 50.0 * t : 0.0;  // hips walking along +Z
        return (8.0 + 4.0 * static_cast<double>(j % 4)) *
               std::sin(2.1 * t + static_cast<double>(j + 2 * c));
      });
  BvhError e;
  auto f = parse_bvh(clip.text, e);
  EXPECT_TRUE(f) << e.to_string();
  return f ? *f : BvhFile{};
}

// The same file in other axes: file axis perm[a] carries sign[a] times the
// original axis a (a proper rotation), for offsets, positions and
// rotations alike (a turn about axis a becomes one about perm[a]).
BvhFile in_axes(BvhFile f, const std::array<int, 3>& perm, const std::array<double, 3>& sign) {
  const auto turn = [&](const Eigen::Vector3d& v) {
    Eigen::Vector3d out;
    for (int a = 0; a < 3; ++a)
      out[perm[static_cast<std::size_t>(a)]] = sign[static_cast<std::size_t>(a)] * v[a];
    return out;
  };
  for (BvhJoint& j : f.joints) {
    j.offset = turn(j.offset);
    j.end_offset = turn(j.end_offset);
    for (std::size_t c = 0; c < j.channels.size(); ++c) {
      const auto ch = static_cast<int>(j.channels[c]);
      const auto axis = static_cast<std::size_t>(ch % 3);
      j.channels[c] = static_cast<BvhChannel>(ch - ch % 3 + perm[axis]);
      for (std::size_t k = 0; k < f.frames; ++k)
        f.values[k * f.channel_count + j.first_channel + c] *= sign[axis];
    }
  }
  return f;
}

std::unique_ptr<BvhMotion> motion(const BvhFile& f, std::optional<std::string> up = {}) {
  BvhImportOptions o;
  o.metres_per_unit = std::nullopt;
  o.start_at_origin = true;
  o.up_axis = std::move(up);
  std::string error;
  auto m = BvhMotion::create(f, auto_joint_map(f).map, skeleton(), o, error);
  EXPECT_TRUE(m) << error;
  return m;
}

void expect_same_joints(const BvhMotion& a, const BvhMotion& b, double tolerance_rad,
                        const char* what) {
  for (const double t : {0.0, 0.5, 1.3, 2.0}) {
    const BodyPose pa = a.pose(skeleton(), t), pb = b.pose(skeleton(), t);
    for (std::size_t j = 0; j < skel::kJointCount; ++j) {
      EXPECT_LT(pa.local[j].angularDistance(pb.local[j]), tolerance_rad)
          << what << ": " << skel::joint_name(static_cast<skel::JointIndex>(j)) << " at " << t;
    }
  }
}

TEST(BvhUpAxis, AZUpFileIsReadAsTheSameMotion) {
  const BvhFile y_up = walking_clip();
  // Y up → Z up, Z (forward) → −Y, as a Z-up exporter writes it.
  const BvhFile z_up = in_axes(y_up, {0, 2, 1}, {1, 1, -1});
  const auto a = motion(y_up), b = motion(z_up), given = motion(z_up, "z"),
             lying = motion(z_up, "y");
  ASSERT_TRUE(a && b && given && lying);
  EXPECT_EQ(a->up_axis(), "+Y");
  EXPECT_EQ(b->up_axis(), "+Z");
  EXPECT_EQ(given->up_axis(), "+Z");
  EXPECT_EQ(lying->up_axis(), "+Y");
  EXPECT_NEAR(b->metres_per_unit(), a->metres_per_unit(), 1e-12);
  expect_same_joints(*a, *b, 1e-9, "found");
  expect_same_joints(*a, *given, 1e-9, "given");
  for (const double t : {0.0, 1.0, 2.0}) {
    const Eigen::Vector3d pa = a->angles(t).root_position, pb = b->angles(t).root_position;
    EXPECT_LT((pa - pb).norm(), 1e-9) << "hips at " << t;
    EXPECT_NEAR(pb.z(), 0.95, 0.05) << "standing: hips height at " << t;
  }
  // Read as Y-up, the same file lies on its back.
  EXPECT_LT(lying->angles(1.0).root_position.z(), 0.5);
}

TEST(BvhUpAxis, FacingBackwardsWithTheCollarbonesFromOnePoint) {
  BvhFile forward = walking_clip();
  // Both collarbones start where the spine ends (3ds Max-style), the
  // shoulders where they were.
  for (BvhJoint& j : forward.joints) {
    if (j.name == "LeftShoulder" || j.name == "RightShoulder") {
      const double x = j.offset.x();
      j.offset.x() = 0;
      for (BvhJoint& c : forward.joints) {
        if (c.parent >= 0 && forward.joints[static_cast<std::size_t>(c.parent)].name == j.name)
          c.offset.x() += x;
      }
    }
  }
  const BvhFile backwards = in_axes(forward, {0, 1, 2}, {-1, 1, -1});  // half a turn about up
  const auto a = motion(forward), b = motion(backwards);
  ASSERT_TRUE(a && b);
  // The trunk's joints as the forward-facing actor's (the chest once took
  // half a turn against the spine); the walk turned round with the body.
  expect_same_joints(*a, *b, 1e-6, "backwards");
}

TEST(BvhUpAxis, NamedAxes) {
  EXPECT_EQ(named_bvh_up("z")->axis, "+Z");
  EXPECT_EQ(named_bvh_up("+Z")->axis, "+Z");
  EXPECT_EQ(named_bvh_up("-y")->axis, "-Y");
  EXPECT_TRUE(named_bvh_up("Y")->to_y_up.isApprox(Eigen::Quaterniond::Identity()));
  EXPECT_LT(
      (named_bvh_up("z")->to_y_up * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitY()).norm(),
      1e-12);
  EXPECT_LT(
      (named_bvh_up("-y")->to_y_up * -Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitY()).norm(),
      1e-12);
  EXPECT_FALSE(named_bvh_up("x"));
  EXPECT_FALSE(named_bvh_up(""));
  EXPECT_FALSE(named_bvh_up("up"));
}

TEST(BvhUpAxis, ASpineThatDoesNotPointOneWayKeepsYUp) {
  BvhFile f = walking_clip();
  // The hips turn the whole body about X through a full circle: the
  // spine points every way in turn, so no axis is up.
  const auto hips = static_cast<std::size_t>(f.find("Hips"));
  for (std::size_t k = 0; k < f.frames; ++k) {
    for (std::size_t c = 0; c < f.joints[hips].channels.size(); ++c) {
      if (f.joints[hips].channels[c] == BvhChannel::x_rotation)
        f.values[k * f.channel_count + f.joints[hips].first_channel + c] =
            360.0 * static_cast<double>(k) / static_cast<double>(f.frames);
    }
  }
  const BvhUp up = detect_bvh_up(f, hips, static_cast<std::size_t>(f.find("Spine1")));
  EXPECT_EQ(up.axis, "+Y");
  EXPECT_TRUE(up.to_y_up.isApprox(Eigen::Quaterniond::Identity()));
}

}  // namespace
}  // namespace demtrack::sim
