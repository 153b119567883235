// `demtrack sim --motion FILE.bvh`: every dev clip (shared/data/mocap,
// beside the project) is recorded with a ground truth that is finite and
// moves; the same clip and seed give the same bytes; broken clips and
// joint maps exit 1 naming the file, the line and the reason.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "daemon/cli/sim_command.hpp"
#include "sim/mcap/mcap_reader.hpp"
#include "sim/recording/recording.hpp"
#include "tests/daemon/replay_commands_fixture.hpp"
#include "tests/source_root.hpp"

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;

struct SimMotion : test::RecordingFiles {
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path(name)) << text;
    return path(name);
  }
};

fs::path mocap_dir() { return fs::path(demtrack::test::shared_dir()) / "data" / "mocap"; }

std::vector<fs::path> dev_clips() {
  std::vector<fs::path> clips;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(mocap_dir(), ec)) {
    if (e.path().extension() == ".bvh") clips.push_back(e.path());
  }
  std::sort(clips.begin(), clips.end());
  return clips;
}

std::string read_bytes(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST_F(SimMotion, EveryDevClipRecordsAMovingFiniteTruth) {
  const auto clips = dev_clips();
  if (clips.empty())
    GTEST_SKIP() << "no dev clips in " << mocap_dir() << " (shared/ beside the project)";
  for (const fs::path& clip : clips) {
    SimCommandOptions o;
    o.output = path(clip.stem().string() + ".mcap");
    o.motion = clip.string();
    o.duration_s = 2;  // a short piece of each clip keeps the suite cheap
    o.calibration = false;
    std::ostringstream out, err;
    ASSERT_EQ(run_sim_command(o, out, err), 0) << clip << ": " << err.str();
    EXPECT_NE(out.str().find("mapped 11: hips="), std::string::npos) << out.str();
    EXPECT_NE(out.str().find("fingers: the glove's scripted motion"), std::string::npos);
    const auto reader = mcap::Reader::open_file(o.output);
    ASSERT_TRUE(reader.ok()) << reader.first_error();
    std::vector<mcap::FrameRecord> truth;
    std::string error;
    for (const auto& msg : reader.read_all()) {
      if (reader.channels().at(msg.channel_id).topic != "/ground_truth") continue;
      auto f = mcap::decode_frame(mcap::kProtobufEncoding, msg.data, error);
      ASSERT_TRUE(f) << error;
      truth.push_back(std::move(*f));
    }
    ASSERT_GT(truth.size(), 150U) << clip;
    double moved = 0;
    for (const auto& frame : truth) {
      for (std::size_t j = 0; j < frame.joints.size(); ++j) {
        for (double v : frame.joints[j].pose) ASSERT_TRUE(std::isfinite(v)) << clip;
        for (std::size_t c = 0; c < 3; ++c)
          moved =
              std::max(moved, std::abs(frame.joints[j].pose[c] - truth.front().joints[j].pose[c]));
      }
    }
    EXPECT_GT(moved, 0.05) << clip << ": the truth should move (rad)";
  }
}

TEST_F(SimMotion, SameClipAndSeedSameBytes) {
  const auto clips = dev_clips();
  if (clips.empty()) GTEST_SKIP() << "no dev clips in " << mocap_dir();
  std::string first;
  for (int run = 0; run < 2; ++run) {
    SimCommandOptions o;
    o.output = path("run" + std::to_string(run) + ".mcap");
    o.motion = clips.front().string();
    o.duration_s = 1;
    o.calibration = false;
    o.seed = 9;
    o.wall_clock_ns = 1'798'000'000'000'000'000;  // the same start: the same log times
    std::ostringstream out, err;
    ASSERT_EQ(run_sim_command(o, out, err), 0) << err.str();
    if (run == 0)
      first = read_bytes(o.output);
    else
      EXPECT_TRUE(read_bytes(o.output) == first);
  }
}

TEST_F(SimMotion, BrokenClipsAndMapsNameTheLine) {
  const std::string good =
      "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition "
      "Zrotation Xrotation Yrotation\n\tJOINT Spine\n\t{\n\t\tOFFSET 0 10 0\n\t\tCHANNELS 3 "
      "Zrotation Xrotation Yrotation\n\t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 10 0\n\t\t}\n\t}\n}\n"
      "MOTION\nFrames: 2\nFrame Time: 0.0333333\n0 95 0 0 0 0 0 0 0\n0 95 0 0 0 0 0 0 5\n";
  struct Case {
    std::string bvh, map, want;
  };
  const std::string bad_channel = [&] {
    std::string s = good;
    s.replace(s.find("CHANNELS 3 Zrotation"), 20, "CHANNELS 3 Qrotation");
    return s;
  }();
  const std::vector<Case> cases = {
      {bad_channel, "",
       "bad.bvh: line 9: CHANNELS of 'Spine': unknown channel 'Qrotation' (Xposition … "
       "Zrotation)"},
      {good.substr(0, good.size() - 4), "",
       "bad.bvh: line 20: MOTION: the file ends after 1 of 2 frames"},
      {good, "Hips = hips\nSpine = spline\n",
       "bad.map: line 2: unknown skeleton joint 'spline' (fusion/skeleton.hpp names, e.g. "
       "right_index_proximal)"},
      {good, "Spine = spine\n", "bad.bvh: joint map: no BVH joint drives 'hips'"},
      {good, "Hips = hips\nArm = left_upper_arm\n",
       "bad.bvh: joint map names BVH joint 'Arm', which the file does not have"},
  };
  for (const Case& c : cases) {
    SimCommandOptions o;
    o.output = path("x.mcap");
    o.motion = write("bad.bvh", c.bvh);
    if (!c.map.empty()) o.joint_map = write("bad.map", c.map);
    std::ostringstream out, err;
    EXPECT_EQ(run_sim_command(o, out, err), 1) << c.want;
    EXPECT_NE(err.str().find(c.want), std::string::npos) << err.str();
  }
  SimCommandOptions o;
  o.output = path("x.mcap");
  o.motion = path("missing.bvh");
  std::ostringstream out, err;
  EXPECT_EQ(run_sim_command(o, out, err), 1);
  EXPECT_NE(err.str().find("missing.bvh: "), std::string::npos) << err.str();
  o.motion.clear();
  o.bvh_scale = 0.01;
  std::ostringstream e2;
  EXPECT_EQ(run_sim_command(o, out, e2), 1);
  EXPECT_NE(e2.str().find("need --motion"), std::string::npos) << e2.str();
}

}  // namespace
}  // namespace demtrack::daemon
