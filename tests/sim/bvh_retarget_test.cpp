// BVH clips of other tools on our skeleton: the joint mapping of each
// naming family, rest-pose retargeting (our limbs point where the actor's
// do, whatever the rest), the C² spline between frames, and broken input.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "fusion/joint_limits.hpp"
#include "sim/bvh/bvh_import.hpp"
#include "sim/bvh/bvh_joint_names.hpp"
#include "sim/bvh/bvh_skeleton.hpp"
#include "sim/motion/spline.hpp"
#include "tests/sim/bvh_test_clips.hpp"

namespace demtrack::sim {
namespace {

using test::Naming;
using test::Rest;
using test::Role;
using R = Role;
using BJ = skel::BodyJoint;
using HJ = skel::HandJoint;
using skel::Side;

constexpr double kDeg = std::numbers::pi / 180;

const skel::Skeleton& skeleton() {
  static const skel::Skeleton s = skel::Skeleton::from_measurements({});
  return s;
}

double zero(std::size_t, std::size_t, std::size_t) { return 0; }

// Seeded angles within ±50° on every rotation channel, frame 0 the rest.
std::function<double(std::size_t, std::size_t, std::size_t)> random_angles(unsigned seed) {
  return [seed](std::size_t k, std::size_t j, std::size_t c) {
    if (k == 0) return 0.0;
    std::mt19937 g(seed * 7919U + static_cast<unsigned>(k * 131 + j * 17 + c));
    return std::uniform_real_distribution<double>(-50, 50)(g);
  };
}

Naming cmu_names() {  // CMU via the ASF→BVH converters most collections use
  return {{R::hips, "Hips"},
          {R::l_leg, "LHipJoint"},
          {R::r_leg, "RHipJoint"},
          {R::lower_back, "LowerBack"},
          {R::mid_back, "Spine"},
          {R::chest, "Spine1"},
          {R::neck, "Neck"},
          {R::l_collar, "LeftShoulder"},
          {R::l_upper, "LeftArm"},
          {R::l_fore, "LeftForeArm"},
          {R::l_hand, "LeftHand"},
          {R::l_thumb1, "LThumb"},
          {R::l_index1, "LeftHandIndex1"},
          {R::r_collar, "RightShoulder"},
          {R::r_upper, "RightArm"},
          {R::r_fore, "RightForeArm"},
          {R::r_hand, "RightHand"},
          {R::r_thumb1, "RThumb"},
          {R::r_index1, "RightHandIndex1"}};
}
Naming cmu_collar_names() {  // the dev clip's converter: Collar, Shoulder, Elbow, Wrist, lhand
  return {{R::hips, "Hips"},
          {R::l_leg, "LHipJoint"},
          {R::r_leg, "RHipJoint"},
          {R::lower_back, "lowerback"},
          {R::mid_back, "Chest"},
          {R::chest, "Chest2"},
          {R::neck, "Neck"},
          {R::l_collar, "LeftCollar"},
          {R::l_upper, "LeftShoulder"},
          {R::l_fore, "LeftElbow"},
          {R::l_wrist0, "LeftWrist"},
          {R::l_hand, "lhand"},
          {R::r_collar, "RightCollar"},
          {R::r_upper, "RightShoulder"},
          {R::r_fore, "RightElbow"},
          {R::r_wrist0, "RightWrist"},
          {R::r_hand, "rhand"}};
}

Naming suffixed_names() {  // _L/_R (Bandai-Namco and others)
  return {{R::hips, "Hips"},           {R::l_leg, "UpperLeg_L"},    {R::r_leg, "UpperLeg_R"},
          {R::lower_back, "Spine"},    {R::chest, "Chest"},         {R::neck, "Neck"},
          {R::l_collar, "Shoulder_L"}, {R::l_upper, "UpperArm_L"},  {R::l_fore, "LowerArm_L"},
          {R::l_hand, "Hand_L"},       {R::r_collar, "Shoulder_R"}, {R::r_upper, "UpperArm_R"},
          {R::r_fore, "LowerArm_R"},   {R::r_hand, "Hand_R"}};
}

Naming mixamo_names() {
  Naming n = {{R::hips, "Hips"},
              {R::l_leg, "LeftUpLeg"},
              {R::r_leg, "RightUpLeg"},
              {R::lower_back, "Spine"},
              {R::mid_back, "Spine1"},
              {R::chest, "Spine2"},
              {R::neck, "Neck"},
              {R::l_collar, "LeftShoulder"},
              {R::l_upper, "LeftArm"},
              {R::l_fore, "LeftForeArm"},
              {R::l_hand, "LeftHand"},
              {R::l_thumb1, "LeftHandThumb1"},
              {R::l_thumb2, "LeftHandThumb2"},
              {R::l_thumb3, "LeftHandThumb3"},
              {R::l_index1, "LeftHandIndex1"},
              {R::l_index2, "LeftHandIndex2"},
              {R::l_index3, "LeftHandIndex3"},
              {R::r_collar, "RightShoulder"},
              {R::r_upper, "RightArm"},
              {R::r_fore, "RightForeArm"},
              {R::r_hand, "RightHand"}};
  for (auto& [role, name] : n) name.insert(0, "mixamorig:");
  return n;
}

Naming unity_names() {  // HumanBodyBones
  return {{R::hips, "Hips"},
          {R::l_leg, "LeftUpperLeg"},
          {R::r_leg, "RightUpperLeg"},
          {R::lower_back, "Spine"},
          {R::mid_back, "Chest"},
          {R::chest, "UpperChest"},
          {R::neck, "Neck"},
          {R::l_collar, "LeftShoulder"},
          {R::l_upper, "LeftUpperArm"},
          {R::l_fore, "LeftLowerArm"},
          {R::l_hand, "LeftHand"},
          {R::l_thumb1, "LeftThumbProximal"},
          {R::l_thumb2, "LeftThumbIntermediate"},
          {R::l_thumb3, "LeftThumbDistal"},
          {R::l_index1, "LeftIndexProximal"},
          {R::l_index2, "LeftIndexIntermediate"},
          {R::l_index3, "LeftIndexDistal"},
          {R::r_collar, "RightShoulder"},
          {R::r_upper, "RightUpperArm"},
          {R::r_fore, "RightLowerArm"},
          {R::r_hand, "RightHand"},
          {R::r_thumb1, "RightThumbProximal"},
          {R::r_index1, "RightIndexProximal"}};
}

Naming our_names() {  // what `demtrack export-bvh` writes
  Naming n;
  const auto put = [&](Role r, skel::JointIndex j) { n[r] = std::string(skel::joint_name(j)); };
  put(R::hips, skel::joint(BJ::hips));
  put(R::lower_back, skel::joint(BJ::spine));
  put(R::chest, skel::joint(BJ::chest));
  put(R::l_collar, skel::joint(BJ::left_shoulder));
  put(R::l_upper, skel::joint(BJ::left_upper_arm));
  put(R::l_fore, skel::joint(BJ::left_forearm));
  put(R::l_hand, skel::joint(Side::left, HJ::wrist));
  put(R::l_index1, skel::joint(Side::left, HJ::index_proximal));
  put(R::r_collar, skel::joint(BJ::right_shoulder));
  put(R::r_upper, skel::joint(BJ::right_upper_arm));
  put(R::r_fore, skel::joint(BJ::right_forearm));
  put(R::r_hand, skel::joint(Side::right, HJ::wrist));
  return n;
}

BvhFile parse(const std::string& text) {
  BvhError e;
  auto f = parse_bvh(text, e);
  EXPECT_TRUE(f) << e.to_string();
  return f ? std::move(*f) : BvhFile{};
}

// "our_joint=BVH joint" for every mapped joint, in skeleton order.
std::string describe(const BvhJointMap& map) {
  std::string s;
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    for (const auto& [name, ours] : map) {
      if (ours == j) s += std::string(skel::joint_name(ours)) + "=" + name + " ";
    }
  }
  return s;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + " ";
  return s;
}

struct NamedFamily {
  std::string name;
  Naming names;
  Rest rest;
  std::string mapped;    // describe() of the map
  std::string unmapped;  // join() of what is left
  std::array<bool, 2> fingers;
};

class JointNames : public ::testing::TestWithParam<NamedFamily> {};

TEST_P(JointNames, MapEachFamily) {
  const NamedFamily& fam = GetParam();
  const BvhFile f = parse(test::make_clip(fam.names, fam.rest, 1, 1 / 30.0, zero).text);
  const BvhAutoMap m = auto_joint_map(f);
  EXPECT_EQ(describe(m.map), fam.mapped);
  EXPECT_EQ(join(m.unmapped), fam.unmapped);
  std::string error;
  const auto motion = BvhMotion::create(f, m.map, skeleton(), {}, error);
  ASSERT_TRUE(motion) << error;
  EXPECT_EQ(motion->drives_fingers(), fam.fingers);
}

INSTANTIATE_TEST_SUITE_P(
    Families, JointNames,
    ::testing::Values(
        NamedFamily{"cmu",
                    cmu_names(),
                    Rest::t_pose,
                    "hips=Hips spine=LowerBack chest=Spine1 left_shoulder=LeftShoulder "
                    "left_upper_arm=LeftArm left_forearm=LeftForeArm right_shoulder=RightShoulder "
                    "right_upper_arm=RightArm right_forearm=RightForeArm left_wrist=LeftHand "
                    "left_index_proximal=LeftHandIndex1 right_wrist=RightHand "
                    "right_index_proximal=RightHandIndex1 ",
                    "LHipJoint RHipJoint Spine Neck LThumb RThumb ",
                    {true, true}},
        // "Shoulder" is the upper arm where a Collar exists; of LeftWrist
        // and lhand (one segment), the deeper drives the wrist.
        NamedFamily{"cmu_collars",
                    cmu_collar_names(),
                    Rest::arms_down,
                    "hips=Hips spine=lowerback chest=Chest2 left_shoulder=LeftCollar "
                    "left_upper_arm=LeftShoulder left_forearm=LeftElbow "
                    "right_shoulder=RightCollar right_upper_arm=RightShoulder "
                    "right_forearm=RightElbow left_wrist=lhand right_wrist=rhand ",
                    "LHipJoint RHipJoint Chest Neck LeftWrist RightWrist ",
                    {false, false}},
        NamedFamily{"side_suffixes",
                    suffixed_names(),
                    Rest::along_x,
                    "hips=Hips spine=Spine chest=Chest left_shoulder=Shoulder_L "
                    "left_upper_arm=UpperArm_L left_forearm=LowerArm_L right_shoulder=Shoulder_R "
                    "right_upper_arm=UpperArm_R right_forearm=LowerArm_R left_wrist=Hand_L "
                    "right_wrist=Hand_R ",
                    "UpperLeg_L UpperLeg_R Neck ",
                    {false, false}},
        NamedFamily{"mixamo",
                    mixamo_names(),
                    Rest::t_pose,
                    "hips=mixamorig:Hips spine=mixamorig:Spine chest=mixamorig:Spine2 "
                    "left_shoulder=mixamorig:LeftShoulder left_upper_arm=mixamorig:LeftArm "
                    "left_forearm=mixamorig:LeftForeArm right_shoulder=mixamorig:RightShoulder "
                    "right_upper_arm=mixamorig:RightArm right_forearm=mixamorig:RightForeArm "
                    "left_wrist=mixamorig:LeftHand left_thumb_metacarpal=mixamorig:LeftHandThumb1 "
                    "left_thumb_proximal=mixamorig:LeftHandThumb2 "
                    "left_thumb_distal=mixamorig:LeftHandThumb3 "
                    "left_index_proximal=mixamorig:LeftHandIndex1 "
                    "left_index_intermediate=mixamorig:LeftHandIndex2 "
                    "left_index_distal=mixamorig:LeftHandIndex3 right_wrist=mixamorig:RightHand ",
                    "mixamorig:LeftUpLeg mixamorig:RightUpLeg mixamorig:Spine1 mixamorig:Neck ",
                    {true, false}},
        NamedFamily{"unity",
                    unity_names(),
                    Rest::t_pose,
                    "hips=Hips spine=Spine chest=UpperChest left_shoulder=LeftShoulder "
                    "left_upper_arm=LeftUpperArm left_forearm=LeftLowerArm "
                    "right_shoulder=RightShoulder right_upper_arm=RightUpperArm "
                    "right_forearm=RightLowerArm left_wrist=LeftHand "
                    "left_thumb_metacarpal=LeftThumbProximal "
                    "left_thumb_proximal=LeftThumbIntermediate left_thumb_distal=LeftThumbDistal "
                    "left_index_proximal=LeftIndexProximal "
                    "left_index_intermediate=LeftIndexIntermediate "
                    "left_index_distal=LeftIndexDistal right_wrist=RightHand "
                    "right_thumb_metacarpal=RightThumbProximal "
                    "right_index_proximal=RightIndexProximal ",
                    "LeftUpperLeg RightUpperLeg Chest Neck ",
                    {true, true}}),
    [](const auto& param_info) { return param_info.param.name; });

TEST(BvhJointNames, OurOwnNames) {
  const BvhFile f = parse(test::make_clip(our_names(), Rest::t_pose, 1, 0.01, zero).text);
  const BvhAutoMap m = auto_joint_map(f);
  EXPECT_EQ(m.map, identity_joint_map(f));
  EXPECT_TRUE(m.unmapped.empty()) << join(m.unmapped);
}

struct Family {
  std::string name;
  Naming names;
  Rest rest;
  int channels;
};

std::vector<Family> families() {
  return {{"cmu_t_pose", cmu_names(), Rest::t_pose, 3},
          {"cmu_collars_arms_down", cmu_collar_names(), Rest::arms_down, 3},
          {"suffixed_along_x", suffixed_names(), Rest::along_x, 6},
          {"mixamo_arms_down", mixamo_names(), Rest::arms_down, 3},
          {"unity_along_x", unity_names(), Rest::along_x, 3},
          {"ours", our_names(), Rest::t_pose, 3}};
}

std::array<dem::DualQuat, skel::kJointCount> our_world(const BvhMotion& m, double t) {
  const BodyPose p = m.pose(skeleton(), t);
  std::array<dem::DualQuat, skel::kJointCount> w;
  skel::forward_kinematics(skeleton(), p.root, p.local, w);
  return w;
}

// A two-frame clip of `fam`, at rest but for the joint playing `role`,
// turned by `zxy` (degrees, ZXY channel order) in frame 1.
BvhFile clip_turning(const Family& fam, Role role, const Eigen::Vector3d& zxy) {
  const test::Clip rest = test::make_clip(fam.names, fam.rest, 1, 0.1, zero, fam.channels);
  const auto joint = static_cast<std::size_t>(
      std::find(rest.joints.begin(), rest.joints.end(), fam.names.at(role)) - rest.joints.begin());
  const std::size_t first = fam.channels == 6 ? 3 : 0;  // after the position channels
  const test::Clip clip = test::make_clip(
      fam.names, fam.rest, 2, 0.1,
      [&](std::size_t k, std::size_t j, std::size_t c) {
        return k == 1 && j == joint && c >= first ? zxy[static_cast<int>(c - first)] : 0.0;
      },
      fam.channels);
  return parse(clip.text);
}

class Retarget : public ::testing::TestWithParam<Family> {};

// The core property: at every frame each arm segment of ours points
// where the actor's does (a unit direction in the world), from the rest
// pose on — whatever the rest, the channel count and the names.
TEST_P(Retarget, LimbsPointWhereTheActorsPoint) {
  const Family& fam = GetParam();
  const test::Clip clip =
      test::make_clip(fam.names, fam.rest, 6, 0.1, random_angles(3), fam.channels);
  const BvhFile f = parse(clip.text);
  const BvhAutoMap am = auto_joint_map(f);
  std::string error;
  const auto m = BvhMotion::create(f, am.map, skeleton(), {}, error);
  ASSERT_TRUE(m) << error;
  const std::vector<std::pair<Role, Role>> segments = {{R::l_upper, R::l_fore},
                                                       {R::l_fore, R::l_hand},
                                                       {R::r_upper, R::r_fore},
                                                       {R::r_fore, R::r_hand}};
  const std::map<Role, skel::JointIndex> ours = {{R::l_upper, skel::joint(BJ::left_upper_arm)},
                                                 {R::l_fore, skel::joint(BJ::left_forearm)},
                                                 {R::l_hand, skel::joint(Side::left, HJ::wrist)},
                                                 {R::r_upper, skel::joint(BJ::right_upper_arm)},
                                                 {R::r_fore, skel::joint(BJ::right_forearm)},
                                                 {R::r_hand, skel::joint(Side::right, HJ::wrist)}};
  for (std::size_t k = 0; k < f.frames; ++k) {
    const auto actor = test::global_positions(f, k);
    const auto w = our_world(*m, static_cast<double>(k) * f.frame_time);
    for (const auto& [a, b] : segments) {
      const Eigen::Vector3d want =
          bvh::from_bvh(actor[static_cast<std::size_t>(f.find(fam.names.at(b)))] -
                        actor[static_cast<std::size_t>(f.find(fam.names.at(a)))])
              .normalized();
      const Eigen::Vector3d got =
          (dem::translation(w[ours.at(b)]) - dem::translation(w[ours.at(a)])).normalized();
      EXPECT_LT((got - want).norm(), 1e-9) << fam.name << " frame " << k << " " << fam.names.at(a);
    }
  }
}

// A rotation of the actor's forearm alone turns ours by the same world
// rotation (frames 0 → 1), and nothing above it moves.
TEST_P(Retarget, AForearmRotationIsOurs) {
  const Family& fam = GetParam();
  // ZXY degrees on the actor's left forearm in frame 1.
  const Eigen::Vector3d zxy(30, 60, -20);
  const BvhFile f = clip_turning(fam, R::l_fore, zxy);
  std::string error;
  const auto m = BvhMotion::create(f, auto_joint_map(f).map, skeleton(), {}, error);
  ASSERT_TRUE(m) << error;
  const Eigen::Quaterniond local_bvh = Eigen::AngleAxisd(zxy[0] * kDeg, Eigen::Vector3d::UnitZ()) *
                                       Eigen::AngleAxisd(zxy[1] * kDeg, Eigen::Vector3d::UnitX()) *
                                       Eigen::AngleAxisd(zxy[2] * kDeg, Eigen::Vector3d::UnitY());
  // Everything above the forearm is at rest (global identity), so the
  // forearm's world change is its local rotation.
  const Eigen::Quaterniond want = bvh::from_bvh(local_bvh);
  const auto w0 = our_world(*m, 0), w1 = our_world(*m, 0.1);
  const skel::JointIndex ours = skel::joint(BJ::left_forearm);
  const Eigen::Quaterniond got = w1[ours].real * w0[ours].real.conjugate();
  EXPECT_LT(got.angularDistance(want), 1e-9) << fam.name;
  // This elbow bends out of our flexion plane: the upper arm takes that
  // as a turn about its own bone (arm_retarget.hpp) and keeps pointing
  // where it did.
  const skel::JointIndex upper = skel::joint(BJ::left_upper_arm);
  const Eigen::Vector3d bone = skeleton().info(upper).bone_axis;
  EXPECT_LT((w1[upper].real * bone - w0[upper].real * bone).norm(), 1e-9) << fam.name;
}

// Pronation belongs to the forearm: an actor's hand turned about the
// forearm's axis (skeletons whose elbow is a hinge put it there) turns our
// forearm, and our wrist keeps only its flexion and deviation. The hand's
// world rotation is the actor's either way.
TEST(Retarget, AHandsTwistBecomesTheForearmsPronation) {
  for (const Family& fam : families()) {
    if (fam.rest != Rest::t_pose) continue;  // the forearm along ±X: X turns about it
    const Eigen::Vector3d zxy(25, 60, 0);    // flexion-ish Z, twist X (degrees)
    const BvhFile f = clip_turning(fam, R::l_hand, zxy);
    std::string error;
    const auto m = BvhMotion::create(f, auto_joint_map(f).map, skeleton(), {}, error);
    ASSERT_TRUE(m) << error;
    const Eigen::Quaterniond actor = bvh::from_bvh(
        Eigen::Quaterniond(Eigen::AngleAxisd(zxy[0] * kDeg, Eigen::Vector3d::UnitZ()) *
                           Eigen::AngleAxisd(zxy[1] * kDeg, Eigen::Vector3d::UnitX())));
    const auto w0 = our_world(*m, 0), w1 = our_world(*m, 0.1);
    const skel::JointIndex wrist = skel::joint(Side::left, HJ::wrist);
    const skel::JointIndex fore = skel::joint(BJ::left_forearm);
    // The hand turns as the actor's did.
    EXPECT_LT((w1[wrist].real * w0[wrist].real.conjugate()).angularDistance(actor), 1e-9)
        << fam.name;
    // The forearm turned about its own bone only, by the hand's twist.
    const Eigen::Quaterniond fore_turn = w1[fore].real * w0[fore].real.conjugate();
    const Eigen::Vector3d bone_world = w0[fore].real * skeleton().info(fore).bone_axis;
    const Eigen::Vector3d v = dem::log_rot(fore_turn);
    EXPECT_GT(v.norm(), 0.5) << fam.name << ": the forearm should have turned";
    EXPECT_LT(v.cross(bone_world).norm(), 1e-9) << fam.name;
    // The wrist keeps flexion then deviation only: its deviation axis (in
    // the hand) stays perpendicular to its flexion axis (in the forearm).
    const BodyPose p = m->pose(skeleton(), 0.1);
    const Eigen::Vector3d& hand_bone = skeleton().info(wrist).bone_axis;
    const Eigen::Vector3d flexion = hand_bone.cross(-Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d deviation = hand_bone.cross(Eigen::Vector3d::UnitY()).normalized();
    EXPECT_NEAR(flexion.dot(p.local[wrist] * deviation), 0.0, 1e-9) << fam.name;
    EXPECT_GT(p.local[wrist].angularDistance(Eigen::Quaterniond::Identity()), 0.15)
        << fam.name << ": the bend stays at the wrist";
  }
}

INSTANTIATE_TEST_SUITE_P(Families, Retarget, ::testing::ValuesIn(families()),
                         [](const auto& param_info) { return param_info.param.name; });

TEST(Retarget, TheRestPoseGivesTheActorsRestPosture) {
  // All channels zero: arms-down rest → our upper arms and forearms hang;
  // our own T-pose rest → our rest (every local rotation identity).
  for (const auto& names : {cmu_collar_names(), mixamo_names()}) {
    const BvhFile f = parse(test::make_clip(names, Rest::arms_down, 1, 0.1, zero).text);
    std::string error;
    const auto m = BvhMotion::create(f, auto_joint_map(f).map, skeleton(), {}, error);
    ASSERT_TRUE(m) << error;
    const auto w = our_world(*m, 0);
    for (const BJ j :
         {BJ::left_upper_arm, BJ::left_forearm, BJ::right_upper_arm, BJ::right_forearm}) {
      const skel::JointIndex i = skel::joint(j);
      EXPECT_LT((w[i].real * skeleton().info(i).bone_axis - Eigen::Vector3d(0, 0, -1)).norm(), 1e-9)
          << skel::joint_name(i);
    }
    // The trunk stands and faces forward.
    const skel::JointIndex chest = skel::joint(BJ::chest);
    EXPECT_LT(w[chest].real.angularDistance(Eigen::Quaterniond::Identity()), 1e-9);
  }
  // (The canonical hand's index finger leaves the wrist at another angle
  // than ours: without it, every segment lies as ours does.)
  Naming ours = our_names();
  ours.erase(R::l_index1);
  const BvhFile f = parse(test::make_clip(ours, Rest::t_pose, 1, 0.1, zero).text);
  std::string error;
  const auto m = BvhMotion::create(f, auto_joint_map(f).map, skeleton(), {}, error);
  ASSERT_TRUE(m) << error;
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    const auto i = static_cast<skel::JointIndex>(j);
    EXPECT_LT(m->local(0, i).angularDistance(Eigen::Quaterniond::Identity()), 1e-12)
        << skel::joint_name(i);
    EXPECT_LT(m->rest_alignment(i).angularDistance(Eigen::Quaterniond::Identity()), 1e-12);
  }
}

TEST(Retarget, BonesAlongXStandUpright) {
  // Bandai's rest lays the trunk along +X; its hips' legs spread along Y
  // and its chest's shoulders along Z. At rest our trunk must still stand
  // (bone up) and face forward: the legs' and shoulders' spreads give the
  // roll about the trunk.
  const BvhFile f = parse(test::make_clip(suffixed_names(), Rest::along_x, 1, 0.1, zero, 6).text);
  std::string error;
  const auto m = BvhMotion::create(f, auto_joint_map(f).map, skeleton(), {}, error);
  ASSERT_TRUE(m) << error;
  // The channels are zero: the actor's hips and chest frames are the
  // world's, so ours are the alignment itself.
  for (const BJ j : {BJ::hips, BJ::chest}) {
    const skel::JointIndex i = skel::joint(j);
    const Eigen::Quaterniond c = m->rest_alignment(i);
    // Our up goes where the actor's trunk points (BVH +X = our −x), our
    // left where its legs/shoulders spread.
    EXPECT_LT((c * Eigen::Vector3d::UnitZ() - Eigen::Vector3d(-1, 0, 0)).norm(), 1e-9)
        << skel::joint_name(i);
  }
  const Eigen::Vector3d hips_left =
      m->rest_alignment(skel::joint(BJ::hips)) * -Eigen::Vector3d::UnitX();
  EXPECT_LT((hips_left - bvh::from_bvh(Eigen::Vector3d(0, -1, 0))).norm(), 1e-9);
  const Eigen::Vector3d chest_left =
      m->rest_alignment(skel::joint(BJ::chest)) * -Eigen::Vector3d::UnitX();
  EXPECT_LT((chest_left - bvh::from_bvh(Eigen::Vector3d(0, 0, 1))).norm(), 1e-9);
}

TEST(Retarget, ScaleFromTheHipsHeight) {
  // The canonical clip's hips stand 95 cm up: with no scale given, the
  // hips come out at our standing height for the body (0.95 m at 1.75 m).
  const BvhFile f = parse(test::make_clip(cmu_names(), Rest::t_pose, 3, 0.1, zero).text);
  BvhImportOptions o;
  o.metres_per_unit = std::nullopt;
  std::string error;
  const auto m = BvhMotion::create(f, auto_joint_map(f).map, skeleton(), o, error);
  ASSERT_TRUE(m) << error;
  EXPECT_NEAR(m->metres_per_unit(), 0.01, 1e-12);
  EXPECT_NEAR(m->angles(0).root_position.z(), 0.95, 1e-12);
  skel::BodyMeasurements body;
  body.height = 2.1;
  const skel::Skeleton tall = skel::Skeleton::from_measurements(body);
  const auto t = BvhMotion::create(f, auto_joint_map(f).map, tall, o, error);
  ASSERT_TRUE(t) << error;
  EXPECT_NEAR(t->angles(0).root_position.z(), 0.95 * 2.1 / 1.75, 1e-12);
}

TEST(BvhInterpolation, AccelerationIsContinuousAcrossFrames) {
  // A 30 fps clip of smooth motion (sinusoids of the elbow and shoulder):
  // angular acceleration at 1 kHz changes by at most a few % per ms, where
  // frame-to-frame slerp jumps by more than its own size at every frame.
  constexpr double kFps = 30;
  const Naming names = cmu_names();
  const test::Clip layout = test::make_clip(names, Rest::t_pose, 1, 1 / kFps, zero);
  const auto idx = [&](Role r) {
    return static_cast<std::size_t>(
        std::find(layout.joints.begin(), layout.joints.end(), names.at(r)) - layout.joints.begin());
  };
  const std::size_t upper = idx(R::l_upper), fore = idx(R::l_fore);
  const test::Clip clip = test::make_clip(names, Rest::t_pose, 90, 1 / kFps,
                                          [&](std::size_t k, std::size_t j, std::size_t c) {
                                            const double t = static_cast<double>(k) / kFps;
                                            if (j == fore)
                                              return (c == 2 ? 50.0 : 10.0) * std::sin(2.1 * t + c);
                                            if (j == upper)
                                              return 30.0 * std::sin(1.3 * t + 2.0 * c);
                                            return 0.0;
                                          });
  const BvhFile f = parse(clip.text);
  std::string error;
  const auto m = BvhMotion::create(f, auto_joint_map(f).map, skeleton(), {}, error);
  ASSERT_TRUE(m) << error;
  const skel::JointIndex j = skel::joint(BJ::left_forearm);
  const auto spline = [&](double t) { return our_world(*m, t)[j].real; };
  const double ratio = test::acceleration_jump_ratio(spline, 0.5, 2.5);
  EXPECT_LT(ratio, 0.05);
  // The same frames slerped: the test does see frame boundaries.
  const auto slerped = [&](double t) {
    const double x = t * kFps;
    const auto k = static_cast<std::size_t>(std::floor(x));
    const Eigen::Quaterniond a = our_world(*m, static_cast<double>(k) / kFps)[j].real;
    const Eigen::Quaterniond b = our_world(*m, static_cast<double>(k + 1) / kFps)[j].real;
    return a.slerp(x - static_cast<double>(k), b);
  };
  EXPECT_GT(test::acceleration_jump_ratio(slerped, 0.5, 2.5), 0.5);
}

TEST(Spline, NaturalCubicThroughTheSamples) {
  // Samples of a line come back as the line; other samples are hit
  // exactly, and the second derivative is continuous at the knots.
  std::vector<double> line, wave;
  for (int k = 0; k < 12; ++k) {
    line.push_back(2.0 + 0.5 * k);
    wave.push_back(std::sin(0.9 * k) + 0.1 * k * k);
  }
  const CubicSpline l(1, line, 0.25);
  double v = 0;
  l.eval(0.3, std::span<double>(&v, 1));
  EXPECT_NEAR(v, 2.0 + 0.5 * 0.3 / 0.25, 1e-12);
  const CubicSpline w(1, wave, 0.25);
  EXPECT_DOUBLE_EQ(w.duration(), 11 * 0.25);
  const auto at = [&](double t) {
    double x = 0;
    w.eval(t, std::span<double>(&x, 1));
    return x;
  };
  for (int k = 0; k < 12; ++k) EXPECT_NEAR(at(0.25 * k), wave[static_cast<std::size_t>(k)], 1e-12);
  constexpr double e = 1e-4;
  for (int k = 1; k < 11; ++k) {
    const double t = 0.25 * k;
    const double left = (at(t) - 2 * at(t - e) + at(t - 2 * e)) / (e * e);
    const double right = (at(t + 2 * e) - 2 * at(t + e) + at(t)) / (e * e);
    EXPECT_NEAR(left, right, 0.05) << k;
  }
  EXPECT_NEAR(at(-5), wave.front(), 1e-12);  // clamped
  EXPECT_NEAR(at(1e300), wave.back(), 1e-12);
}

TEST(Spline, RotationCoordinatesStayContinuousPastHalfATurn) {
  // Two full turns about z in 10° steps: the coordinates keep growing
  // (no jump at π), and each still gives its rotation.
  std::vector<Eigen::Quaterniond> q;
  for (int k = 0; k <= 72; ++k)
    q.emplace_back(Eigen::AngleAxisd(k * 10 * kDeg, Eigen::Vector3d(0.1, 0.2, 1).normalized()));
  const auto v = rotation_coordinates(q, Eigen::Quaterniond::Identity());
  for (std::size_t k = 1; k < v.size(); ++k) {
    EXPECT_NEAR((v[k] - v[k - 1]).norm(), 10 * kDeg, 1e-9) << k;
    EXPECT_LT(dem::exp_rot(v[k]).angularDistance(q[k]), 1e-9);
  }
}

TEST(BvhHostile, CreateNamesTheReason) {
  BvhError e;
  std::string error;
  const std::string head =
      "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation "
      "Xrotation Yrotation\n}\nMOTION\n";
  const auto empty = parse_bvh(head + "Frames: 0\nFrame Time: 0.1\n", e);
  ASSERT_TRUE(empty) << e.to_string();
  EXPECT_FALSE(BvhMotion::create(*empty, auto_joint_map(*empty).map, skeleton(), {}, error));
  EXPECT_EQ(error, "the BVH has no frames");
  const auto huge =
      parse_bvh(head + "Frames: 2\nFrame Time: 0.1\n0 0 0 0 0 0\n1e300 1e300 0 0 0 0\n", e);
  ASSERT_TRUE(huge) << e.to_string();
  BvhImportOptions o;
  o.metres_per_unit = std::nullopt;
  EXPECT_FALSE(BvhMotion::create(*huge, auto_joint_map(*huge).map, skeleton(), o, error));
  EXPECT_EQ(error, "frame 1: the hips position overflows");
  // Wild angles and a single joint still give finite poses.
  const auto wild = parse_bvh(head +
                                  "Frames: 3\nFrame Time: 0.04\n0 0 0 1e200 -1e200 7e15\n"
                                  "0 0 0 0 0 0\n3 4 5 720 -900 33\n",
                              e);
  ASSERT_TRUE(wild) << e.to_string();
  const auto m = BvhMotion::create(*wild, auto_joint_map(*wild).map, skeleton(), o, error);
  ASSERT_TRUE(m) << error;
  for (double t : {0.0, 0.013, 0.05, 1e9}) {
    const BodyPose p = m->pose(skeleton(), t);
    EXPECT_TRUE(p.root.real.coeffs().allFinite() && p.root.dual.coeffs().allFinite()) << t;
  }
}

}  // namespace
}  // namespace demtrack::sim
