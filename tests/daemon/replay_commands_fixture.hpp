// A small recording for the info / recover / export-bvh command suites:
// two devices' packets, a few /frames of a known motion, an attachment and
// the pipeline metadata, written with small chunks so cutting it keeps
// most of its data.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "fusion/dem.hpp"
#include "sim/recording/recording.hpp"

namespace demtrack::daemon::test {

namespace fs = std::filesystem;

class RecordingFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("demtrack-replay-cmd-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  /// The right elbow flexes at 1 rad/s from 0; frames every 10 ms over `seconds`.
  static constexpr double kElbowRate = 1.0;

  /// Writes the recording; returns its path.
  std::string write_recording(const std::string& name, double seconds = 1.0) const {
    std::string p = path(name);
    mcap::WriterOptions wo;
    wo.chunk_size = 4096;
    // A zero clock offset: log times equal the record times the tests name.
    auto rec = mcap::Recorder::open_file(p, wo, mcap::ClockMapping{});
    rec->add_device({"usb:2639:0003:sn=T1", Transport::usb, "xbus", "xsens-mti-usb"});
    rec->add_device({"hid:5d70:0001:sn=G1", Transport::hid, "5dt-ultra", "5dt-ultra-14-right"});
    rec->attach_profile("xsens-mti-usb.toml", "application/toml", "name = \"xsens-mti-usb\"\n", 0);
    rec->add_metadata("demtrack.pipeline", {{"version", "1"}, {"body.height", "1.8"}});
    const auto n = static_cast<int>(seconds * 100);
    for (int k = 0; k <= n; ++k) {
      const std::int64_t t = 1'000'000'000 + k * 10'000'000LL;
      Packet a;
      a.device_id = "usb:2639:0003:sn=T1";
      a.transport = Transport::usb;
      a.kind = PacketKind::usb_in;
      a.t_ns = t;
      a.seq = static_cast<std::uint64_t>(k);
      a.bytes.assign(40, static_cast<std::uint8_t>(k));
      rec->record_packet(a, t);
      Packet g = a;
      g.device_id = "hid:5d70:0001:sn=G1";
      g.transport = Transport::hid;
      g.kind = PacketKind::hid_input;
      g.bytes.assign(20, static_cast<std::uint8_t>(255 - k));
      rec->record_packet(g, t);
      mcap::FrameRecord f;
      f.t_ns = t;
      mcap::JointState hips{"hips", {0, 0, 0, 0, 0, 0.95}, {}, 1};
      const double angle = kElbowRate * static_cast<double>(k) * 0.01;
      mcap::JointState elbow{
          "right_forearm", {0, 0, angle, 0.3, 0, 0}, {0, 0, kElbowRate, 0, 0, 0}, 1};
      f.joints = {hips, elbow};
      rec->record_frame(f, t);
    }
    EXPECT_TRUE(rec->close());
    return p;
  }

  /// A copy of `src` cut to `fraction` of its size.
  std::string cut(const std::string& src, double fraction, const std::string& name) const {
    std::ifstream in(src, std::ios::binary);
    std::vector<char> bytes((std::istreambuf_iterator<char>(in)), {});
    bytes.resize(static_cast<std::size_t>(static_cast<double>(bytes.size()) * fraction));
    std::string p = path(name);
    std::ofstream(p, std::ios::binary)
        .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    return p;
  }

  static std::string read(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

  fs::path dir_;
};

}  // namespace demtrack::daemon::test
