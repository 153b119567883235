// `demtrack export-csv` on a `demtrack sim` recording: the CSV's cells are
// the recorded frames' values in degrees (checked against the frames read
// straight from the MCAP file), the truth sits beside them, --joints picks
// and orders the columns, and bad input is a clear exit 1.
// (tests/daemon/export-csv-check.py reads the same CSV with python's csv module.)
#include "daemon/cli/export_csv_command.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "daemon/cli/sim_command.hpp"
#include "sim/mcap/mcap_reader.hpp"
#include "sim/recording/recording.hpp"
#include "tests/daemon/replay_commands_fixture.hpp"

namespace demtrack::daemon {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

// A plain RFC 4180 reader for our output (no quoted fields: none of our
// cells holds a comma or a quote).
std::vector<std::vector<std::string>> read_csv(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::vector<std::vector<std::string>> rows;
  for (std::string line; std::getline(f, line);) {
    EXPECT_FALSE(line.empty());
    EXPECT_EQ(line.back(), '\r') << "lines end in CRLF";
    if (!line.empty() && line.back() == '\r') line.pop_back();
    std::vector<std::string> cells;
    std::stringstream s(line);
    for (std::string c; std::getline(s, c, ',');) cells.push_back(c);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    rows.push_back(std::move(cells));
  }
  return rows;
}

struct ExportCsvCommand : test::RecordingFiles {
  std::string simulate() {
    SimCommandOptions o;
    o.output = path("s.mcap");
    o.duration_s = 0.5;
    o.calibration = false;
    std::ostringstream out, err;
    EXPECT_EQ(run_sim_command(o, out, err), 0) << err.str();
    return o.output;
  }
};

TEST_F(ExportCsvCommand, CellsAreTheRecordedFramesInDegreesWithTheTruthBeside) {
  const std::string rec = simulate();
  ExportCsvOptions o;
  o.input = rec;
  o.output = path("s.csv");
  o.progress = false;
  std::ostringstream out, err;
  ASSERT_EQ(run_export_csv(o, out, err), 0) << err.str();

  // The frames and truths as recorded, read independently.
  const mcap::Reader r = mcap::Reader::open_file(rec);
  std::vector<mcap::FrameRecord> frames;
  std::map<std::int64_t, mcap::FrameRecord> truth;
  r.for_each_message(mcap::Order::log_time, [&](const mcap::MessageRef& m) {
    std::string why;
    if (m.channel && m.channel->topic == "/frames")
      frames.push_back(*mcap::decode_frame(m.channel->message_encoding, m.data, why));
    if (m.channel && m.channel->topic == "/ground_truth") {
      auto t = mcap::decode_frame(m.channel->message_encoding, m.data, why);
      truth[t->t_ns] = *t;
    }
    return true;
  });
  ASSERT_GT(frames.size(), 10U);
  EXPECT_NE(out.str().find("wrote " + o.output + ": " + std::to_string(frames.size()) +
                           " rows of " + std::to_string(frames[0].joints.size()) + " joints, " +
                           std::to_string(frames.size()) + " with ground truth"),
            std::string::npos)
      << out.str();

  const auto rows = read_csv(o.output);
  ASSERT_EQ(rows.size(), frames.size() + 1);
  const auto& head = rows[0];
  const std::size_t per_joint = 15;  // 7 values, flags, 7 true values
  ASSERT_EQ(head.size(), 2 + per_joint * frames[0].joints.size());
  EXPECT_EQ(head[0], "t_s");
  EXPECT_EQ(head[1], "t_ns");
  std::map<std::string, std::size_t> col;
  for (std::size_t i = 0; i < head.size(); ++i) col[head[i]] = i;
  for (const auto& name :
       {"right_forearm.rx_deg", "right_forearm.angle_deg", "right_forearm.wz_dps",
        "right_forearm.flags", "right_forearm.true_angle_deg", "left_index_proximal.true_wx_dps"})
    EXPECT_TRUE(col.count(name)) << name;

  for (std::size_t k = 0; k < frames.size(); ++k) {
    const auto& cells = rows[k + 1];
    ASSERT_EQ(cells.size(), head.size()) << "row " << k;
    EXPECT_EQ(cells[1], std::to_string(frames[k].t_ns));
    EXPECT_NEAR(std::stod(cells[0]), static_cast<double>(frames[k].t_ns - frames[0].t_ns) * 1e-9,
                1e-6);
    const auto& tr = truth.at(frames[k].t_ns);
    for (std::size_t j = 0; j < frames[k].joints.size(); ++j) {
      const auto& js = frames[k].joints[j];
      const std::string& n = js.name;
      const auto cell = [&](const char* c) {
        std::string key = n;
        key += '.';
        key += c;
        return std::stod(cells[col.at(key)]);
      };
      EXPECT_NEAR(cell("rx_deg"), js.pose[0] * kDeg, 1e-6) << n;
      EXPECT_NEAR(cell("rz_deg"), js.pose[2] * kDeg, 1e-6) << n;
      EXPECT_NEAR(cell("angle_deg"), std::hypot(js.pose[0], js.pose[1], js.pose[2]) * kDeg, 1e-6)
          << n;
      EXPECT_NEAR(cell("wy_dps"), js.velocity[1] * kDeg, 1e-6) << n;
      EXPECT_EQ(cells[col.at(std::string(n).append(".flags"))], flag_names(js.flags)) << n;
      EXPECT_NEAR(cell("true_ry_deg"), tr.joints[j].pose[1] * kDeg, 1e-6) << n;
      EXPECT_NEAR(cell("true_wx_dps"), tr.joints[j].velocity[0] * kDeg, 1e-6) << n;
    }
  }
}

TEST_F(ExportCsvCommand, JointsOptionPicksAndOrdersTheColumns) {
  const std::string rec = simulate();
  ExportCsvOptions o;
  o.input = rec;
  o.output = path("two.csv");
  o.joints = {"right_wrist", "right_forearm"};
  o.progress = false;
  std::ostringstream out, err;
  ASSERT_EQ(run_export_csv(o, out, err), 0) << err.str();
  const auto rows = read_csv(o.output);
  ASSERT_GT(rows.size(), 1U);
  ASSERT_EQ(rows[0].size(), 2U + 2 * 15);
  EXPECT_EQ(rows[0][2], "right_wrist.rx_deg");
  EXPECT_EQ(rows[0][17], "right_forearm.rx_deg");
  EXPECT_EQ(rows[0][9], "right_wrist.flags");
}

TEST_F(ExportCsvCommand, UnknownJointAndNoFramesAreExitOne) {
  const std::string rec = simulate();
  ExportCsvOptions o;
  o.input = rec;
  o.output = path("bad.csv");
  o.joints = {"right_elbow"};
  o.progress = false;
  std::ostringstream out, err;
  EXPECT_EQ(run_export_csv(o, out, err), 1);
  EXPECT_NE(err.str().find("unknown joint 'right_elbow'; the recording has: hips, spine"),
            std::string::npos)
      << err.str();
  EXPECT_FALSE(std::ifstream(o.output).good()) << "no partial CSV is left";

  ExportCsvOptions missing;
  missing.input = path("nothing.mcap");
  missing.output = path("x.csv");
  std::ostringstream out2, err2;
  EXPECT_EQ(run_export_csv(missing, out2, err2), 1);
  EXPECT_FALSE(err2.str().empty());
}

TEST_F(ExportCsvCommand, FlagNames) {
  EXPECT_EQ(flag_names(0x1U | 0x2U | 0x4U | (1U << 8U)),
            "valid|tracked|angular_velocity|interpolated");
  EXPECT_EQ(flag_names(0x10U | (6U << 8U)), "limit|fixed");
  EXPECT_EQ(flag_names(5U << 8U), "invalid");
  EXPECT_EQ(flag_names(42U << 8U), "source_42");
}

}  // namespace
}  // namespace demtrack::daemon
