// What our OSC encoder writes, read back by liblo (a third-party reader):
// every argument type, bundles with a time tag, and whole VMC frames must
// give liblo the addresses, type tags and values we meant to send.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "daemon/outputs/vmc/osc_message.hpp"
#include "daemon/outputs/vmc/vmc_coordinates.hpp"
#include "daemon/outputs/vmc/vmc_encoder.hpp"
#include "fusion/dem.hpp"
#include "tests/daemon/liblo_osc_reader.hpp"
#include "tests/daemon/osc_every_type.hpp"
#include "tests/daemon/output_test_support.hpp"

namespace demtrack::daemon {
namespace {

using test::liblo_read;
using test::LoMessage;

void expect_every_type(const LoMessage& m) {
  EXPECT_EQ(m.address, test::kEveryTypeAddress);
  EXPECT_EQ(m.type_tags, "ifsbhdtTF");
  ASSERT_EQ(m.args.size(), 9u);
  EXPECT_EQ(std::get<std::int32_t>(m.args[0]), -7);
  EXPECT_EQ(std::get<float>(m.args[1]), 0.1f);
  EXPECT_EQ(std::get<std::string>(m.args[2]), "Left\"Hand");
  EXPECT_EQ(std::get<std::vector<std::uint8_t>>(m.args[3]),
            std::vector<std::uint8_t>(test::kEveryTypeBlob.begin(), test::kEveryTypeBlob.end()));
  EXPECT_EQ(std::get<std::int64_t>(m.args[4]), -9000000000123);
  EXPECT_EQ(std::get<double>(m.args[5]), 3.141592653589793);
  EXPECT_EQ(std::get<test::LoTimeTag>(m.args[6]).value, (std::uint64_t{3900000000} << 32) | 5);
  EXPECT_EQ(std::get<bool>(m.args[7]), true);
  EXPECT_EQ(std::get<bool>(m.args[8]), false);
}

TEST(OscLibloConformance, ReadsEveryArgumentTypeOfABareMessage) {
  std::vector<std::uint8_t> bytes;
  const auto args = test::every_type_args();
  osc::append_message(bytes, test::kEveryTypeAddress, args);
  const auto r = liblo_read(bytes);
  ASSERT_TRUE(r.packet) << r.error;
  EXPECT_FALSE(r.packet->is_bundle);
  ASSERT_EQ(r.packet->messages.size(), 1u);
  expect_every_type(r.packet->messages[0]);
}

TEST(OscLibloConformance, ReadsABundlesTimeTagAndElementsInOrder) {
  std::vector<std::uint8_t> bytes;
  osc::BundleWriter w(bytes);
  w.begin(test::kEveryTypeBundleTag);
  const auto args = test::every_type_args();
  w.add(test::kEveryTypeAddress, args);
  w.add("/demtrack/empty", {});
  const std::array<osc::Arg, 1> s = {osc::Str{""}};  // the shortest string: four NULs
  w.add("/s", s);
  const auto r = liblo_read(bytes);
  ASSERT_TRUE(r.packet) << r.error;
  EXPECT_TRUE(r.packet->is_bundle);
  EXPECT_EQ(r.packet->time_tag, test::kEveryTypeBundleTag);
  ASSERT_EQ(r.packet->messages.size(), 3u);
  expect_every_type(r.packet->messages[0]);
  EXPECT_EQ(r.packet->messages[1].address, "/demtrack/empty");
  EXPECT_EQ(r.packet->messages[1].type_tags, "");
  EXPECT_EQ(std::get<std::string>(r.packet->messages[2].args.at(0)), "");
}

TEST(OscLibloConformance, ReadsStringsOfEveryPaddingLength) {
  for (std::size_t n = 0; n < 9; ++n) {
    const std::string text(n, 'a');
    std::vector<std::uint8_t> bytes;
    const std::array<osc::Arg, 2> args = {osc::Str{text}, std::int32_t{42}};
    osc::append_message(bytes, std::string("/") + std::string(n, 'p'), args);
    const auto r = liblo_read(bytes);
    ASSERT_TRUE(r.packet) << n << ": " << r.error;
    EXPECT_EQ(r.packet->messages.at(0).address, "/" + std::string(n, 'p'));
    EXPECT_EQ(std::get<std::string>(r.packet->messages[0].args.at(0)), text);
    EXPECT_EQ(std::get<std::int32_t>(r.packet->messages[0].args.at(1)), 42);
  }
}

// The oracle is only as good as its strictness: liblo must refuse the
// mistakes an encoder could make, or a test reading our bytes with it
// would pass them.
TEST(OscLibloConformance, LibloRejectsMalformedBytes) {
  std::vector<std::uint8_t> good;
  const std::array<osc::Arg, 2> args = {osc::Str{"name"}, 1.0f};
  osc::append_message(good, "/x/y", args);
  ASSERT_TRUE(liblo_read(good).packet);

  auto rejected = [](std::vector<std::uint8_t> b) { return !liblo_read(b).packet; };
  std::vector<std::uint8_t> b = good;
  b[6] = 'z';  // padding after "/x/y\0"
  EXPECT_TRUE(rejected(b)) << "non-zero string padding";
  b = good;
  b[9] = 'q';  // type tag
  EXPECT_TRUE(rejected(b)) << "unknown type tag";
  b = good;
  b.resize(b.size() - 4);  // the float cut off
  EXPECT_TRUE(rejected(b)) << "truncated argument";
  b = good;
  b.insert(b.end(), 4, 0);
  EXPECT_TRUE(rejected(b)) << "bytes after the last argument";

  std::vector<std::uint8_t> bundle;
  osc::BundleWriter w(bundle);
  w.begin();
  w.add("/x/y", args);
  ASSERT_TRUE(liblo_read(bundle).packet);
  b = bundle;
  b[19] = 200;  // element size past the end
  EXPECT_TRUE(rejected(b)) << "element past the end";
  b = bundle;
  b[19] = static_cast<std::uint8_t>(b[19] - 2);  // not a multiple of 4
  EXPECT_TRUE(rejected(b)) << "element size not a multiple of 4";
}

// A VMC bone's pose in Unity's parent bone, stated independently of the
// encoder: the chain's local poses composed from the bone's own joint up
// to (not including) its Unity parent's joint.
struct BonePose {
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
};
BonePose expected_pose(const fusion::Frame& f, const skel::Skeleton& s, const vmc::BoneMapping& b) {
  std::vector<skel::JointIndex> chain;  // bone's joint first
  for (skel::JointIndex k = b.joint; k != b.parent && k != skel::kNoParent; k = s.info(k).parent) {
    chain.push_back(k);
  }
  BonePose p;
  for (auto it = chain.rbegin(); it != chain.rend(); ++it) {  // outermost first
    const fusion::JointState& js = f.joints[*it];
    const Eigen::Vector3d offset = s.info(*it).parent == skel::kNoParent
                                       ? dem::translation(js.local)
                                       : s.info(*it).rest_offset;
    p.t = p.t + p.q * offset;
    p.q = p.q * js.local.real.normalized();
  }
  return p;
}

void expect_vmc_frame(VmcOptions::Mode mode) {
  const auto skeleton = skel::Skeleton::from_measurements({});
  vmc::Encoder encoder(mode, skeleton);
  const fusion::Frame frame = test::random_frame(skeleton, 77);
  encoder.encode(frame, 12.345, vmc::CalibrationState::calibrated);

  std::vector<LoMessage> messages;
  for (std::size_t i = 0; i < encoder.datagram_count(); ++i) {
    const auto d = encoder.datagram(i);
    EXPECT_LT(d.size(), vmc::kMaxDatagram);
    const auto r = liblo_read(d);
    ASSERT_TRUE(r.packet) << "datagram " << i << ": " << r.error;
    EXPECT_TRUE(r.packet->is_bundle);
    EXPECT_EQ(r.packet->time_tag, osc::kImmediately);
    messages.insert(messages.end(), r.packet->messages.begin(), r.packet->messages.end());
  }
  const auto bones = encoder.bones();
  ASSERT_EQ(messages.size(), 1 + bones.size() + 2);

  const LoMessage& root = messages.front();
  EXPECT_EQ(root.address, "/VMC/Ext/Root/Pos");
  EXPECT_EQ(root.type_tags, "sfffffff");
  EXPECT_EQ(std::get<std::string>(root.args.at(0)), "root");
  for (std::size_t k = 1; k < 7; ++k) EXPECT_EQ(std::get<float>(root.args.at(k)), 0.0f);
  EXPECT_EQ(std::get<float>(root.args.at(7)), 1.0f);

  for (std::size_t b = 0; b < bones.size(); ++b) {
    const LoMessage& m = messages[1 + b];
    ASSERT_EQ(m.address, "/VMC/Ext/Bone/Pos");
    ASSERT_EQ(m.type_tags, "sfffffff");
    EXPECT_EQ(std::get<std::string>(m.args[0]), bones[b].unity_name);
    const BonePose p = expected_pose(frame, skeleton, bones[b]);
    const Eigen::Vector3d tu = vmc::to_unity(p.t);
    const Eigen::Quaterniond qu = vmc::to_unity(p.q);
    const std::array<double, 7> want = {tu.x(), tu.y(), tu.z(), qu.x(), qu.y(), qu.z(), qu.w()};
    for (std::size_t k = 0; k < 7; ++k) {
      // float32 on the wire; the composition order may differ in the last bits.
      EXPECT_NEAR(std::get<float>(m.args[1 + k]), want[k], 1e-6)
          << bones[b].unity_name << " argument " << 1 + k;
    }
  }

  const LoMessage& ok = messages[1 + bones.size()];
  EXPECT_EQ(ok.address, "/VMC/Ext/OK");
  EXPECT_EQ(ok.type_tags, "iiii");
  const std::array<std::int32_t, 4> want_ok = {1, 3, 0, 1};
  for (std::size_t k = 0; k < 4; ++k) EXPECT_EQ(std::get<std::int32_t>(ok.args.at(k)), want_ok[k]);

  const LoMessage& t = messages.back();
  EXPECT_EQ(t.address, "/VMC/Ext/T");
  EXPECT_EQ(t.type_tags, "f");
  EXPECT_EQ(std::get<float>(t.args.at(0)), 12.345f);
}

TEST(OscLibloConformance, ReadsAWholePerformerFrame) {
  expect_vmc_frame(VmcOptions::Mode::performer);
}

TEST(OscLibloConformance, ReadsAWholeAssistantFrame) {
  expect_vmc_frame(VmcOptions::Mode::assistant);
}

}  // namespace
}  // namespace demtrack::daemon
