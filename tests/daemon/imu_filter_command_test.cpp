// `demtrack imu-filter` on small generated CSVs: output shape and accuracy,
// and exact errors for malformed input.
#include "daemon/cli/imu_filter_command.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include "daemon/cli/csv_reader.hpp"

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;
constexpr double kDeg = std::numbers::pi / 180.0;

class ImuFilterCommand : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("demtrack-imu-filter-" +
            std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }

  static std::string read(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }

  // Runs the command and returns its exit code; stderr text into *err.
  static int run(const ImuFilterOptions& o, std::string* err) {
    std::ostringstream e;
    const int rc = run_imu_filter(o, e);
    *err = e.str();
    return rc;
  }

  fs::path dir_;
};

// A resting sensor, yawed 60° from north and tilted 20° about x, sampled at
// 100 Hz for `seconds`. mag_mode: 0 all rows, 1 no mag columns, 2 every
// other row's mag empty.
const Eigen::Quaterniond kTruth =
    Eigen::Quaterniond(Eigen::AngleAxisd(60 * kDeg, Eigen::Vector3d::UnitZ())) *
    Eigen::Quaterniond(Eigen::AngleAxisd(20 * kDeg, Eigen::Vector3d::UnitX()));

std::string resting_csv(double seconds, int mag_mode, double t0 = 0.0) {
  std::ostringstream s;
  s.precision(17);
  s << (mag_mode == 1 ? "t,gx,gy,gz,ax,ay,az\n" : "t,gx,gy,gz,ax,ay,az,mx,my,mz\n");
  const Eigen::Vector3d acc = kTruth.conjugate() * Eigen::Vector3d(0, 0, 9.81);
  const Eigen::Vector3d mag = kTruth.conjugate() * Eigen::Vector3d(0, 20, -45);
  const int n = static_cast<int>(seconds * 100.0);
  for (int i = 0; i < n; ++i) {
    s << t0 + i * 0.01 << ",0,0,0," << acc.x() << ',' << acc.y() << ',' << acc.z();
    if (mag_mode == 0 || (mag_mode == 2 && i % 2 == 0)) {
      s << ',' << mag.x() << ',' << mag.y() << ',' << mag.z();
    } else if (mag_mode == 2) {
      s << ",,,";
    }
    s << '\n';
  }
  return s.str();
}

struct OutRow {
  std::string t;
  Eigen::Quaterniond q;
};

std::vector<OutRow> parse_output(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "t,qw,qx,qy,qz");
  std::vector<OutRow> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) f.push_back(c);
    EXPECT_EQ(f.size(), 5u) << line;
    if (f.size() != 5) continue;
    rows.push_back({f[0], Eigen::Quaterniond(std::stod(f[1]), std::stod(f[2]), std::stod(f[3]),
                                             std::stod(f[4]))});
  }
  return rows;
}

TEST_F(ImuFilterCommand, WritesOneOrientationPerRowRelativeToEnu) {
  const std::string in = write("in.csv", resting_csv(12.0, 0));
  std::string err;
  ASSERT_EQ(run({in, path("out.csv"), false, std::nullopt}, &err), 0) << err;
  EXPECT_EQ(err, "");
  const auto rows = parse_output(read(path("out.csv")));
  ASSERT_EQ(rows.size(), 1200u);
  EXPECT_EQ(rows[0].t, "0");
  EXPECT_EQ(rows[1].t, "0.01");
  EXPECT_LT(rows.back().q.angularDistance(kTruth), 0.2 * kDeg);
  for (const auto& r : rows) ASSERT_NEAR(r.q.norm(), 1.0, 1e-12);
}

TEST_F(ImuFilterCommand, NoMagGivesSixDWithItsOwnHeading) {
  const std::string in = write("in.csv", resting_csv(6.0, 0));
  std::string err;
  ASSERT_EQ(run({in, path("out.csv"), true, std::nullopt}, &err), 0) << err;
  const auto rows = parse_output(read(path("out.csv")));
  ASSERT_EQ(rows.size(), 600u);
  const Eigen::Quaterniond q = rows.back().q;
  // Inclination right, heading not from the magnetometer (60° off).
  const Eigen::Vector3d up_est = q.conjugate() * Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d up_true = kTruth.conjugate() * Eigen::Vector3d::UnitZ();
  EXPECT_LT(std::acos(std::min(1.0, up_est.dot(up_true))), 0.2 * kDeg);
  EXPECT_GT(q.angularDistance(kTruth), 50 * kDeg);
}

TEST_F(ImuFilterCommand, AbsentAndEmptyMagColumnsAreAccepted) {
  std::string err;
  const std::string absent = write("absent.csv", resting_csv(3.0, 1));
  ASSERT_EQ(run({absent, path("a.csv"), false, std::nullopt}, &err), 0) << err;
  EXPECT_EQ(parse_output(read(path("a.csv"))).size(), 300u);

  const std::string sparse = write("sparse.csv", resting_csv(12.0, 2));
  ASSERT_EQ(run({sparse, path("s.csv"), false, std::nullopt}, &err), 0) << err;
  const auto rows = parse_output(read(path("s.csv")));
  ASSERT_EQ(rows.size(), 1200u);
  EXPECT_LT(rows.back().q.angularDistance(kTruth), 0.2 * kDeg);
}

TEST_F(ImuFilterCommand, RateOptionOverridesTheTimestamps) {
  // Same samples; one file with jittered t. With --rate 100 both must give
  // bit-identical orientations, and t is copied through unchanged.
  std::string regular = resting_csv(4.0, 0);
  std::string jittered;
  {
    std::istringstream in(regular);
    std::string line;
    int i = 0;
    while (std::getline(in, line)) {
      if (i > 0) {
        const auto comma = line.find(',');
        std::ostringstream t;
        t.precision(17);
        t << (i - 1) * 0.01 + (i % 3) * 0.003;
        line = t.str() + line.substr(comma);
      }
      jittered += line + "\n";
      ++i;
    }
  }
  std::string err;
  ASSERT_EQ(run({write("r.csv", regular), path("r.out"), false, 100.0}, &err), 0) << err;
  ASSERT_EQ(run({write("j.csv", jittered), path("j.out"), false, 100.0}, &err), 0) << err;
  ASSERT_EQ(run({path("j.csv"), path("j2.out"), false, std::nullopt}, &err), 0) << err;
  const auto r = parse_output(read(path("r.out")));
  const auto j = parse_output(read(path("j.out")));
  const auto j2 = parse_output(read(path("j2.out")));
  ASSERT_EQ(r.size(), j.size());
  ASSERT_EQ(r.size(), j2.size());
  bool timestamps_mattered = false;
  for (std::size_t i = 0; i < r.size(); ++i) {
    ASSERT_EQ(r[i].q.coeffs(), j[i].q.coeffs()) << i;
    timestamps_mattered |= r[i].q.coeffs() != j2[i].q.coeffs();
  }
  EXPECT_TRUE(timestamps_mattered);
  // t is copied through as written, not re-formatted.
  std::istringstream lines(jittered);
  std::string line5;
  for (int i = 0; i <= 5; ++i) std::getline(lines, line5);  // header + 5 rows
  EXPECT_EQ(j[4].t, line5.substr(0, line5.find(',')));
  EXPECT_NE(j[4].t, r[4].t);
}

TEST_F(ImuFilterCommand, NonFiniteSamplesAreSkippedAndReported) {
  std::string text = resting_csv(3.0, 0);
  text += "3.0,nan,0,0,0,0,9.81,1,2,3\n3.01,0,0,0,inf,0,9.81,1,2,3\n";
  std::string err;
  ASSERT_EQ(run({write("in.csv", text), path("out.csv"), false, std::nullopt}, &err), 0);
  EXPECT_NE(err.find("skipped 1 non-finite gyro"), std::string::npos) << err;
  EXPECT_NE(err.find("ignored 1 non-finite acc"), std::string::npos) << err;
  const auto rows = parse_output(read(path("out.csv")));
  ASSERT_EQ(rows.size(), 302u);
  EXPECT_TRUE(rows.back().q.coeffs().allFinite());
}

struct BadCase {
  const char* name;
  const char* text;
  const char* error;  // after "imu-filter: <file>"
};

TEST_F(ImuFilterCommand, MalformedInputGivesExactErrors) {
  const BadCase cases[] = {
      {"not_number", "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n0.01,0,abc,0,0,0,9.8\n",
       ":3:8: column 'gy': 'abc' is not a number"},
      {"trailing", "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8x\n",
       ":2:13: column 'az': '9.8x' is not a number"},
      {"empty_gyro", "t,gx,gy,gz,ax,ay,az\n0,0,,0,0,0,9.8\n", ":2:5: column 'gy': empty field"},
      {"field_count", "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n0.01,0,0,0,0,9.8\n",
       ":3:1: expected 7 fields, got 6"},
      {"missing_col", "t,gx,gy,ax,ay,az\n0,0,0,0,0,9.8\n", ":1:1: missing column 'gz' in header"},
      {"unknown_col", "t,gx,gy,gz,ax,ay,az,temp\n", ":1:1: unknown column 'temp' in header"},
      {"partial_mag_hdr", "t,gx,gy,gz,ax,ay,az,mx,my\n",
       ":1:1: header has only some of mx,my,mz (need all three or none)"},
      {"partial_mag_row", "t,gx,gy,gz,ax,ay,az,mx,my,mz\n0,0,0,0,0,0,9.8,1,,3\n",
       ":2:19: column 'my': empty field (mx,my,mz must be all set or all empty)"},
      {"nan_time", "t,gx,gy,gz,ax,ay,az\nnan,0,0,0,0,0,9.8\n",
       ":2:1: column 't': time must be a finite number of seconds"},
      {"empty_file", "", ": empty file (expected a header line)"},
  };
  for (const BadCase& c : cases) {
    const std::string in = write(std::string(c.name) + ".csv", c.text);
    std::string err;
    EXPECT_EQ(run({in, path("out.csv"), false, std::nullopt}, &err), 1) << c.name;
    EXPECT_EQ(err, "imu-filter: " + in + c.error + "\n") << c.name;
  }
}

TEST_F(ImuFilterCommand, RateCannotBeDerivedFromOneRow) {
  const std::string in = write("one.csv", "t,gx,gy,gz,ax,ay,az\n0,0,0,0,0,0,9.8\n");
  std::string err;
  EXPECT_EQ(run({in, path("out.csv"), false, std::nullopt}, &err), 1);
  EXPECT_EQ(err,
            "imu-filter: " + in +
                ": cannot derive the sample rate from t (fewer than two increasing timestamps); "
                "pass --rate HZ\n");
  EXPECT_EQ(run({in, path("out.csv"), false, 50.0}, &err), 0) << err;
  EXPECT_EQ(parse_output(read(path("out.csv"))).size(), 1u);
}

TEST_F(ImuFilterCommand, MissingInputAndUnwritableOutputAreErrors) {
  std::string err;
  EXPECT_EQ(run({path("nope.csv"), path("out.csv"), false, std::nullopt}, &err), 1);
  EXPECT_EQ(err, "imu-filter: cannot open " + path("nope.csv") + ": No such file or directory\n");
  const std::string in = write("in.csv", resting_csv(1.0, 0));
  EXPECT_EQ(run({in, path("no/such/dir/out.csv"), false, std::nullopt}, &err), 1);
  EXPECT_EQ(err.rfind("imu-filter: cannot write " + path("no/such/dir/out.csv"), 0), 0u) << err;
}

TEST(ImuCsv, DerivedRateIsTheMedianStep) {
  std::vector<ImuCsvRow> rows(6);
  const double t[] = {0.0, 0.01, 0.02, 0.5, 0.51, 0.52};  // one gap
  for (int i = 0; i < 6; ++i) rows[i].t_s = t[i];
  ASSERT_TRUE(derive_rate_hz(rows).has_value());
  EXPECT_NEAR(*derive_rate_hz(rows), 100.0, 1e-6);
}

}  // namespace
}  // namespace demtrack::daemon
