// The VMC output end to end: a receiver on loopback decodes what the sink
// sent with liblo (a third-party OSC reader) and checks bone names, counts, datagram sizes,
// and that the rotations, converted back to our frame, are the frame's.
#include "daemon/outputs/vmc/vmc_sink.hpp"

#include <gtest/gtest.h>

#include <map>
#include <set>
#include <string>

#include "daemon/outputs/vmc/vmc_bones.hpp"
#include "daemon/outputs/vmc/vmc_coordinates.hpp"
#include "fusion/frame_assembler.hpp"
#include "tests/daemon/liblo_osc_reader.hpp"
#include "tests/daemon/output_test_support.hpp"

namespace demtrack::daemon {
namespace {

struct ReceivedBone {
  Eigen::Vector3d position;  // Unity frame
  Eigen::Quaterniond rotation;
};

struct ReceivedFrame {
  std::map<std::string, ReceivedBone> bones;
  std::vector<std::string> order;  // addresses in arrival order
  std::vector<std::int32_t> ok;
  std::optional<float> time;
  int root_messages = 0;
  std::size_t datagrams = 0;
  std::size_t largest = 0;
};

// Reads datagrams until /VMC/Ext/T (the last message of a frame).
ReceivedFrame receive_frame(test::UdpReceiver& rx) {
  ReceivedFrame f;
  while (!f.time) {
    auto d = rx.receive();
    if (!d) {
      ADD_FAILURE() << "frame incomplete: no /VMC/Ext/T";
      return f;
    }
    ++f.datagrams;
    f.largest = std::max(f.largest, d->size());
    const test::LoReadResult r = test::liblo_read(*d);
    if (!r.packet) {
      ADD_FAILURE() << r.error;
      return f;
    }
    EXPECT_TRUE(r.packet->is_bundle);
    for (const test::LoMessage& m : r.packet->messages) {
      f.order.push_back(m.address);
      if (m.address == "/VMC/Ext/Bone/Pos") {
        EXPECT_EQ(m.type_tags, "sfffffff");
        auto v = [&](std::size_t i) { return static_cast<double>(std::get<float>(m.args[i])); };
        ReceivedBone b{Eigen::Vector3d(v(1), v(2), v(3)),
                       Eigen::Quaterniond(v(7), v(4), v(5), v(6))};
        EXPECT_TRUE(f.bones.emplace(std::get<std::string>(m.args[0]), b).second)
            << "bone sent twice: " << std::get<std::string>(m.args[0]);
      } else if (m.address == "/VMC/Ext/Root/Pos") {
        ++f.root_messages;
        EXPECT_EQ(m.type_tags, "sfffffff");
        EXPECT_EQ(std::get<std::string>(m.args[0]), "root");
      } else if (m.address == "/VMC/Ext/OK") {
        EXPECT_EQ(m.type_tags, "iiii");
        for (const auto& a : m.args) f.ok.push_back(std::get<std::int32_t>(a));
      } else if (m.address == "/VMC/Ext/T") {
        EXPECT_EQ(m.type_tags, "f");
        f.time = std::get<float>(m.args[0]);
      } else {
        ADD_FAILURE() << "unexpected address " << m.address;
      }
    }
  }
  return f;
}

double angle_between(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return a.angularDistance(b);
}

class VmcSinkTest : public ::testing::Test {
 protected:
  std::unique_ptr<FrameSink> make(VmcOptions::Mode mode, double rate_hz = 0) {
    VmcOptions o;
    o.mode = mode;
    o.port = rx_.port();
    o.rate_hz = rate_hz;
    std::string error;
    auto sink = make_vmc_sink(o, skeleton_, error);
    EXPECT_TRUE(sink) << error;
    return sink;
  }
  skel::Skeleton skeleton_ = skel::Skeleton::from_measurements({});
  test::UdpReceiver rx_;
};

TEST_F(VmcSinkTest, PerformerSendsArmsAndFingersAsLocalRotationsInUnitysFrame) {
  auto sink = make(VmcOptions::Mode::performer);
  const fusion::Frame frame = test::random_frame(skeleton_, 7);
  sink->write(frame);
  const ReceivedFrame got = receive_frame(rx_);

  const std::set<std::string> expected_names = {"Hips",
                                                "Spine",
                                                "Chest",
                                                "LeftShoulder",
                                                "LeftUpperArm",
                                                "LeftLowerArm",
                                                "LeftHand",
                                                "RightShoulder",
                                                "RightUpperArm",
                                                "RightLowerArm",
                                                "RightHand",
                                                "LeftThumbProximal",
                                                "LeftThumbIntermediate",
                                                "LeftThumbDistal",
                                                "LeftIndexProximal",
                                                "LeftIndexIntermediate",
                                                "LeftIndexDistal",
                                                "LeftMiddleProximal",
                                                "LeftMiddleIntermediate",
                                                "LeftMiddleDistal",
                                                "LeftRingProximal",
                                                "LeftRingIntermediate",
                                                "LeftRingDistal",
                                                "LeftLittleProximal",
                                                "LeftLittleIntermediate",
                                                "LeftLittleDistal",
                                                "RightThumbProximal",
                                                "RightThumbIntermediate",
                                                "RightThumbDistal",
                                                "RightIndexProximal",
                                                "RightIndexIntermediate",
                                                "RightIndexDistal",
                                                "RightMiddleProximal",
                                                "RightMiddleIntermediate",
                                                "RightMiddleDistal",
                                                "RightRingProximal",
                                                "RightRingIntermediate",
                                                "RightRingDistal",
                                                "RightLittleProximal",
                                                "RightLittleIntermediate",
                                                "RightLittleDistal"};
  std::set<std::string> names;
  for (const auto& [n, b] : got.bones) names.insert(n);
  EXPECT_EQ(names, expected_names);
  EXPECT_EQ(got.root_messages, 1);
  EXPECT_EQ(got.order.front(), "/VMC/Ext/Root/Pos");
  EXPECT_EQ(got.order.back(), "/VMC/Ext/T");
  EXPECT_LT(got.largest, 1400u);
  EXPECT_GE(got.datagrams, 3u);  // 41 bones × 88 bytes do not fit in one
  EXPECT_EQ(got.ok, (std::vector<std::int32_t>{1, 3, 0, 1}));
  EXPECT_FLOAT_EQ(*got.time, 0.0f);

  // Expected local poses from the world poses (independent of the
  // encoder's chain walk): σ = world(Unity parent)⁻¹ world(joint).
  for (const auto& [name, b] : got.bones) {
    const vmc::BoneMapping* m = vmc::find_bone(name);
    ASSERT_NE(m, nullptr) << name;
    const dem::DualQuat& wj = frame.joints[m->joint].world;
    const dem::DualQuat local =
        m->parent == skel::kNoParent ? wj : dem::inverse(frame.joints[m->parent].world) * wj;
    const Eigen::Quaterniond back = vmc::to_unity(b.rotation);
    EXPECT_LT(angle_between(back, local.real), 1e-6) << name;
    EXPECT_LT((vmc::to_unity(b.position) - dem::translation(local)).norm(), 1e-6) << name;
  }
}

TEST_F(VmcSinkTest, ConvertsAxesByTheDocumentedSwap) {
  // Our +z (up) is Unity's +y; our +y (forward) Unity's +z. A right-handed
  // 90° turn about our up axis (x → y) moves Unity's x to Unity's z,
  // which is a left-handed +90° turn about Unity's up axis.
  const Eigen::Quaterniond ours(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()));
  const Eigen::Quaterniond unity = vmc::to_unity(ours);
  const Eigen::Vector3d x_unity = vmc::to_unity(Eigen::Vector3d(1, 0, 0));
  EXPECT_TRUE((unity * x_unity).isApprox(vmc::to_unity(Eigen::Vector3d(0, 1, 0)), 1e-12));
  EXPECT_TRUE((unity * x_unity).isApprox(Eigen::Vector3d(0, 0, 1), 1e-12));
  EXPECT_TRUE(vmc::to_unity(Eigen::Vector3d(1, 2, 3)).isApprox(Eigen::Vector3d(1, 3, 2)));
  EXPECT_TRUE(vmc::to_unity(vmc::to_unity(ours)).coeffs().isApprox(ours.coeffs()));
}

TEST_F(VmcSinkTest, InvalidJointsGoOutInTheFusersNeutralPoseAndClearTrackingStatus) {
  // The pose every other output shows for a joint with no data (the
  // N-pose with open hands), not VMC's T-pose: the Agent looks the same
  // in every receiver, and a hand does not jump when its glove drops out.
  auto sink = make(VmcOptions::Mode::performer);
  fusion::Frame frame = test::random_frame(skeleton_, 8);
  const auto idx = skel::joint(skel::Side::left, skel::HandJoint::index_intermediate);
  frame.joints[idx].flags.orientation_valid = false;
  const auto mid = skel::joint(skel::Side::right, skel::HandJoint::middle_distal);
  frame.joints[mid].local.real.coeffs().setConstant(std::nan(""));
  sink->write(frame);
  const ReceivedFrame got = receive_frame(rx_);
  const auto neutral = fusion::neutral_pose(skeleton_);
  EXPECT_LT(
      angle_between(got.bones.at("LeftIndexIntermediate").rotation, vmc::to_unity(neutral[idx])),
      1e-6);
  EXPECT_LT(angle_between(got.bones.at("RightMiddleDistal").rotation, vmc::to_unity(neutral[mid])),
            1e-6);
  // The neutral hand is open, not flat: the intermediate phalanx is bent.
  EXPECT_GT(angle_between(vmc::to_unity(neutral[idx]), Eigen::Quaterniond::Identity()), 1e-3);
  for (const auto& [n, b] : got.bones) {
    EXPECT_TRUE(b.rotation.coeffs().allFinite()) << n;
    EXPECT_TRUE(b.position.allFinite()) << n;
  }
  // A neighbour keeps its own rotation.
  const auto dist = skel::joint(skel::Side::left, skel::HandJoint::index_distal);
  EXPECT_LT(angle_between(got.bones.at("LeftIndexDistal").rotation,
                          vmc::to_unity(frame.joints[dist].local.real.normalized())),
            1e-6);
  EXPECT_EQ(got.ok.at(3), 0);  // tracking status
  EXPECT_EQ(static_cast<VmcSink*>(sink.get())->neutral_bones(), 2u);
}

TEST_F(VmcSinkTest, AssistantSendsHandsOnly) {
  auto sink = make(VmcOptions::Mode::assistant);
  sink->write(test::random_frame(skeleton_, 9));
  const ReceivedFrame got = receive_frame(rx_);
  EXPECT_EQ(got.bones.size(), 32u);
  for (const auto& [n, b] : got.bones) {
    EXPECT_TRUE(n.find("Hand") != std::string::npos || n.find("Proximal") != std::string::npos ||
                n.find("Intermediate") != std::string::npos ||
                n.find("Distal") != std::string::npos)
        << n;
  }
  EXPECT_EQ(got.bones.count("LeftUpperArm"), 0u);
  EXPECT_EQ(got.bones.count("Hips"), 0u);
  EXPECT_EQ(default_vmc_port(VmcOptions::Mode::assistant), 39540);
  EXPECT_EQ(default_vmc_port(VmcOptions::Mode::performer), 39539);
}

TEST_F(VmcSinkTest, DecimatesToTheRateOnFrameTime) {
  auto sink = make(VmcOptions::Mode::assistant, 60);
  for (int i = 0; i < 100; ++i) {  // 1 s of 100 Hz frames
    fusion::Frame f = test::random_frame(skeleton_, 10);
    f.t_ns = 5'000'000'000 + std::int64_t{i} * 10'000'000;
    sink->write(f);
  }
  const SinkStats s = sink->stats();
  EXPECT_EQ(s.frames, 60u);
  EXPECT_EQ(s.errors, 0u);
  std::size_t frames = 0;
  std::size_t datagrams = 0;
  float last_time = -1;
  while (frames < 60) {
    const ReceivedFrame f = receive_frame(rx_);
    if (!f.time) break;
    EXPECT_GT(*f.time, last_time);
    last_time = *f.time;
    datagrams += f.datagrams;
    ++frames;
  }
  EXPECT_EQ(frames, 60u);
  EXPECT_EQ(s.messages, datagrams);
  EXPECT_NEAR(last_time, 0.99f, 0.011f);
}

TEST_F(VmcSinkTest, ANoReceiverIsNotListeningNotAnErrorAndGoesOn) {
  // A port nobody listens on: loopback answers with ICMP port unreachable,
  // which the connected socket reports on a later send.
  std::uint16_t dead_port = 0;
  {
    test::UdpReceiver gone;
    dead_port = gone.port();
  }
  VmcOptions o;
  o.port = dead_port;
  o.rate_hz = 0;
  std::string error;
  auto sink = make_vmc_sink(o, skeleton_, error);
  ASSERT_TRUE(sink) << error;
  for (int i = 0; i < 5; ++i) sink->write(test::random_frame(skeleton_, 20 + i));
  const SinkStats s = sink->stats();
  EXPECT_EQ(s.frames, 5u);
  EXPECT_GT(s.refused, 0u);
  EXPECT_TRUE(s.not_listening);
  EXPECT_EQ(s.errors, 0u) << s.last_error;
}

TEST(VmcFactory, RejectsABadAddress) {
  VmcOptions o;
  o.address = "not an address";
  std::string error;
  EXPECT_EQ(make_vmc_sink(o, skel::Skeleton::from_measurements({}), error), nullptr);
  EXPECT_NE(error.find("bad address 'not an address'"), std::string::npos) << error;
}

}  // namespace
}  // namespace demtrack::daemon
