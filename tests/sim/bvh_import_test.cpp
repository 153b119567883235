// BVH parsing and joint maps: well-formed files of other tools' shapes
// map onto the skeleton; malformed ones fail with the line at fault.
#include "sim/bvh/bvh_import.hpp"

#include <gtest/gtest.h>

#include <numbers>

namespace demtrack::sim {
namespace {

// A small file in the common mocap shape: cm, ZXY on the root and an
// intermediate joint ("Spine1") our skeleton lacks.
constexpr std::string_view kSmall = R"(HIERARCHY
ROOT Hips
{
	OFFSET 0 0 0
	CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
	JOINT Spine1
	{
		OFFSET 0 10 0
		CHANNELS 3 Zrotation Xrotation Yrotation
		JOINT RightArm {
			OFFSET -20 30 0
			CHANNELS 3 Zrotation Xrotation Yrotation
			End Site
			{
				OFFSET -30 0 0
			}
		}
	}
}
MOTION
Frames: 2
Frame Time: 0.5
0 95 0  0 0 0   0 0 0   0 0 0
10 95 0  0 0 90   0 0 0   0 0 30
)";

constexpr std::string_view kMap = R"(# mocap names → ours
Hips = hips
RightArm = right_upper_arm   # the shoulder ball joint
)";

TEST(BvhImport, ParsesHierarchyAndMotion) {
  BvhError e;
  const auto f = parse_bvh(kSmall, e);
  ASSERT_TRUE(f) << e.to_string();
  ASSERT_EQ(f->joints.size(), 3U);
  EXPECT_EQ(f->joints[2].name, "RightArm");
  EXPECT_EQ(f->joints[2].parent, 1);
  EXPECT_EQ(f->joints[2].line, 10);
  EXPECT_TRUE(f->joints[2].has_end_site);
  EXPECT_EQ(f->channel_count, 12U);
  EXPECT_EQ(f->joints[2].first_channel, 9U);
  EXPECT_EQ(f->frames, 2U);
  EXPECT_DOUBLE_EQ(f->value(1, 11), 30.0);
}

TEST(BvhImport, MapsThroughIntermediateJoints) {
  BvhError e;
  const auto f = parse_bvh(kSmall, e);
  ASSERT_TRUE(f);
  const auto map = parse_joint_map(kMap, e);
  ASSERT_TRUE(map) << e.to_string();
  const skel::Skeleton s = skel::Skeleton::from_measurements({});
  std::string error;
  BvhImportOptions o;
  o.metres_per_unit = 0.01;
  const auto m = BvhMotion::create(*f, *map, s, o, error);
  ASSERT_TRUE(m) << error;
  EXPECT_DOUBLE_EQ(m->duration(), 0.5);
  const skel::JointIndex arm = skel::joint(skel::BodyJoint::right_upper_arm);
  const skel::JointIndex hips = skel::joint(skel::BodyJoint::hips);
  // Frame 1: hips yawed 90° about BVH Y (= our z); the arm's global is the
  // hips' then Spine1's (identity) then its own 30° about BVH Y.
  const Eigen::Quaterniond hips_world = m->local(1, hips);  // identity by construction
  EXPECT_LT(hips_world.angularDistance(Eigen::Quaterniond::Identity()), 1e-15);
  const double deg = std::numbers::pi / 180;
  // Our arm's parent chain (shoulder, chest, spine) is unmapped: they follow
  // the hips, so the arm's local rotation is the 30° about our z.
  const Eigen::Quaterniond expect(Eigen::AngleAxisd(30 * deg, Eigen::Vector3d::UnitZ()));
  EXPECT_LT(m->local(1, arm).angularDistance(expect), 1e-12);
  const BodyPose p = m->pose(s, 0.5);
  const Eigen::Quaterniond root_rot = p.root.real;
  const Eigen::Quaterniond yaw(Eigen::AngleAxisd(90 * deg, Eigen::Vector3d::UnitZ()));
  EXPECT_LT(root_rot.angularDistance(yaw), 1e-12);
  // Halfway: interpolated.
  const BodyPose half = m->pose(s, 0.25);
  EXPECT_NEAR(half.local[arm].angularDistance(Eigen::Quaterniond::Identity()), 15 * deg, 1e-12);
  // Root position: BVH x = 10 cm (character's left) → our −x, in metres.
  const BodyAngles a = m->angles(0.5);
  EXPECT_NEAR(a.root_position.x(), -0.10, 1e-12);
  EXPECT_NEAR(a.root_position.z(), 0.95, 1e-12);
  EXPECT_NEAR(a.heading, 90 * deg, 1e-12);
}

struct Bad {
  std::string text;
  std::string error;
};

TEST(BvhImport, MalformedFilesNameTheLine) {
  const std::string head =
      "HIERARCHY\nROOT a\n{\n\tOFFSET 0 0 0\n\tCHANNELS 3 Xrotation Yrotation Zrotation\n";
  const std::vector<Bad> cases = {
      {"", "line 1: expected 'HIERARCHY', found the end of the file"},
      {"HIERARCHY\nMOTION\n", "line 2: HIERARCHY without a ROOT"},
      {"HIERARCHY\nROOT a\n{\n\tOFFSET 0 x 0\n",
       "line 4: OFFSET of 'a': expected a finite number, found 'x'"},
      {"HIERARCHY\nROOT a\n{\n\tOFFSET 0 0 0\n\tCHANNELS 2 Xrotation Wrotation\n",
       "line 5: CHANNELS of 'a': unknown channel 'Wrotation' (Xposition … Zrotation)"},
      {"HIERARCHY\nROOT a\n{\n\tOFFSET 0 0 0\n\tCHANNELS 7\n",
       "line 5: CHANNELS of 'a': expected a count 0…6, found '7'"},
      {head + "\tJOINT a\n\t{\n", "line 6: joint 'a' declared twice (first on line 2)"},
      {head + "}\nMOTION\nFrames: 2\nFrame Time: 0.1\n1 2 3\n4 5\n",
       "line 11: MOTION: the file ends after 1 of 2 frames"},
      {head + "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1 nan 3\n",
       "line 10: frame 0, channel 1: expected a finite number, found 'nan'"},
      {head + "}\nMOTION\nFrames: 1\nFrame Time: 0\n",
       "line 9: Frame Time: expected a positive number of seconds, found '0'"},
      {head + "}\nMOTION\nFrames: 1\nFrame Time: 0.1\n1 2 3 4\n",
       "line 10: more values than 1 frames (found '4')"},
      {head + "\tJOINT b\n", "line 6: expected '{', found the end of the file"},
  };
  for (const Bad& c : cases) {
    BvhError e;
    EXPECT_FALSE(parse_bvh(c.text, e)) << c.text;
    EXPECT_EQ(e.to_string(), c.error) << c.text;
  }
}

TEST(BvhImport, LimitsAreCheckedBeforeAllocating) {
  BvhError e;
  BvhLimits l;
  l.max_values = 100;
  const std::string text =
      "HIERARCHY\nROOT a\n{\nOFFSET 0 0 0\nCHANNELS 3 Xrotation Yrotation Zrotation\n}\n"
      "MOTION\nFrames: 1000000000\nFrame Time: 0.1\n";
  EXPECT_FALSE(parse_bvh(text, e, l));
  EXPECT_EQ(e.message, "1000000000 frames of 3 channels: more than 100 values");
  std::string deep = "HIERARCHY\nROOT r\n{\nOFFSET 0 0 0\nCHANNELS 0\n";
  for (int i = 0; i < 300; ++i)
    deep += "JOINT j" + std::to_string(i) + "\n{\nOFFSET 0 0 0\nCHANNELS 0\n";
  EXPECT_FALSE(parse_bvh(deep, e));
  EXPECT_EQ(e.message, "joints nested deeper than 256");
}

TEST(BvhImport, JointMapErrors) {
  BvhError e;
  EXPECT_FALSE(parse_joint_map("Hips = hips\nArm = right_upperarm\n", e));
  EXPECT_EQ(e.to_string(),
            "line 2: unknown skeleton joint 'right_upperarm' (fusion/skeleton.hpp names, e.g. "
            "right_index_proximal)");
  EXPECT_FALSE(parse_joint_map("\n# x\nHips = hips\nHips = spine\n", e));
  EXPECT_EQ(e.to_string(), "line 4: BVH joint 'Hips' mapped twice (first on line 3)");
  EXPECT_FALSE(parse_joint_map("Hips hips\n", e));
  EXPECT_EQ(e.line, 1);
  // The map must name joints the file has, and drive the hips.
  const auto f = parse_bvh(kSmall, e);
  ASSERT_TRUE(f);
  const skel::Skeleton s = skel::Skeleton::from_measurements({});
  std::string error;
  EXPECT_FALSE(BvhMotion::create(*f, {{"LeftArm", 4}}, s, {}, error));
  EXPECT_EQ(error, "joint map names BVH joint 'LeftArm', which the file does not have");
  EXPECT_FALSE(BvhMotion::create(*f, {{"RightArm", 7}}, s, {}, error));
  EXPECT_EQ(error, "joint map: no BVH joint drives 'hips'");
}

}  // namespace
}  // namespace demtrack::sim
