// The user's calibration file: bit-exact round trips through text and
// disk, strict validation with the exact messages (file, line, column,
// key), and atomic saving.
#include "devices/pipeline/calibration_file.hpp"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

namespace demtrack {
namespace {

namespace fs = std::filesystem;

fusion::GloveCalibration fitted_glove(double gain) {
  fusion::GloveCalibration g;
  for (const auto pose : {fusion::HandCalibrationPose::open, fusion::HandCalibrationPose::grip,
                          fusion::HandCalibrationPose::fist, fusion::HandCalibrationPose::spread}) {
    GloveSample s;
    for (std::size_t i = 0; i < 14; ++i) {
      const auto sensor = static_cast<GloveSensor>(i);
      const auto ref = fusion::sensor_angle(sensor, fusion::reference_hand(pose));
      s.set(sensor, 0, 0.05 + gain * ref.value_or(0.0) / 2.0 + 0.001 * static_cast<double>(i));
    }
    g.capture(pose, s);
  }
  EXPECT_FALSE(g.fit().has_value());
  return g;
}

UserCalibration sample_calibration() {
  UserCalibration c;
  c.user = "Zoë \"quoted\" O'Neil";
  c.written = "2026-12-13T06:30:00Z";
  c.body.height = 1.8123456789012345;
  c.body.forearm = 0.27;
  c.imus.push_back(
      {"left_forearm_imu",
       0,
       {Eigen::Quaterniond(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized())),
        -2.9876543210987654, true}});
  c.imus.push_back({"right_hand_imu", 3, {Eigen::Quaterniond::Identity(), 0.0, false}});
  c.gloves[1] = fitted_glove(0.9);
  return c;
}

void expect_same(const UserCalibration& a, const UserCalibration& b) {
  EXPECT_EQ(a.format_version, b.format_version);
  EXPECT_EQ(a.user, b.user);
  EXPECT_EQ(a.written, b.written);
  EXPECT_EQ(a.body.height, b.body.height);
  EXPECT_EQ(a.body.forearm, b.body.forearm);
  EXPECT_EQ(a.body.upper_arm, b.body.upper_arm);
  ASSERT_EQ(a.imus.size(), b.imus.size());
  for (std::size_t i = 0; i < a.imus.size(); ++i) {
    EXPECT_EQ(a.imus[i].slot, b.imus[i].slot);
    EXPECT_EQ(a.imus[i].sensor, b.imus[i].sensor);
    // Bit-identical, not merely close: 17 significant digits round-trip.
    EXPECT_EQ(a.imus[i].calibration.segment_to_sensor.coeffs(),
              b.imus[i].calibration.segment_to_sensor.coeffs());
    EXPECT_EQ(a.imus[i].calibration.heading, b.imus[i].calibration.heading);
    EXPECT_EQ(a.imus[i].calibration.calibrated, b.imus[i].calibration.calibrated);
  }
  for (std::size_t s = 0; s < 2; ++s) {
    ASSERT_EQ(a.gloves[s].has_value(), b.gloves[s].has_value()) << s;
    if (a.gloves[s]) {
      EXPECT_EQ(a.gloves[s]->serialize(), b.gloves[s]->serialize());
    }
  }
}

class TempDir : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("demtrack-calib-test-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::vector<std::string> entries() const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir_)) out.push_back(e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
  }
  fs::path dir_;
};

std::string read_all(const fs::path& p) {
  std::ifstream in(p);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(CalibrationFile, TextRoundTripIsBitExact) {
  const UserCalibration c = sample_calibration();
  const std::string text = format_calibration(c);
  const auto r = parse_calibration(text, "mem.toml");
  ASSERT_TRUE(r.errors.empty()) << r.errors.front().to_string() << "\n" << text;
  expect_same(c, *r.calibration);
  // And the text is stable: formatting what was read gives the same text.
  EXPECT_EQ(format_calibration(*r.calibration), text);
}

TEST_F(TempDir, SaveAndLoadRoundTrip) {
  const UserCalibration c = sample_calibration();
  const std::string path = (dir_ / "alice.toml").string();
  ASSERT_FALSE(save_calibration(c, path).has_value());
  const auto r = load_calibration(path);
  ASSERT_TRUE(r.errors.empty()) << r.errors.front().to_string();
  expect_same(c, *r.calibration);
  EXPECT_EQ(entries(), std::vector<std::string>{"alice.toml"});  // no temporary left behind
}

TEST_F(TempDir, SaveStampsTheTimeWhenUnset) {
  UserCalibration c = sample_calibration();
  c.written.clear();
  const std::string path = (dir_ / "c.toml").string();
  ASSERT_FALSE(save_calibration(c, path).has_value());
  const auto r = load_calibration(path);
  ASSERT_TRUE(r.errors.empty()) << r.errors.front().to_string();
  EXPECT_EQ(r.calibration->written.size(), 20u);
  EXPECT_EQ(r.calibration->written.back(), 'Z');
}

TEST_F(TempDir, FailedSaveLeavesTheOldFileUntouched) {
  const std::string path = (dir_ / "c.toml").string();
  ASSERT_FALSE(save_calibration(sample_calibration(), path).has_value());
  const std::string before = read_all(path);

  UserCalibration bad = sample_calibration();
  bad.imus[0].calibration.heading = std::numeric_limits<double>::quiet_NaN();
  const auto err = save_calibration(bad, path);
  ASSERT_TRUE(err.has_value());
  EXPECT_EQ(*err, path + ": not saved: imu[0] (left_forearm_imu) has a non-finite value");

  bad = sample_calibration();
  bad.imus[1].calibration.segment_to_sensor.coeffs() << 0.0, 0.0, 0.0, 2.0;
  ASSERT_TRUE(save_calibration(bad, path).has_value());
  EXPECT_EQ(read_all(path), before);
  EXPECT_EQ(entries(), std::vector<std::string>{"c.toml"});
}

TEST_F(TempDir, SaveIntoAMissingFolderFailsCleanly) {
  const std::string path = (dir_ / "no-such-dir" / "c.toml").string();
  const auto err = save_calibration(sample_calibration(), path);
  ASSERT_TRUE(err.has_value());
  EXPECT_NE(err->find("cannot create"), std::string::npos) << *err;
  EXPECT_FALSE(fs::exists(path));
}

TEST_F(TempDir, SaveReplacesAnExistingFile) {
  const std::string path = (dir_ / "c.toml").string();
  ASSERT_FALSE(save_calibration(sample_calibration(), path).has_value());
  UserCalibration c = sample_calibration();
  c.user = "bob";
  ASSERT_FALSE(save_calibration(c, path).has_value());
  const auto r = load_calibration(path);
  ASSERT_TRUE(r.errors.empty());
  EXPECT_EQ(r.calibration->user, "bob");
}

TEST(CalibrationFile, MissingFileIsAnError) {
  const auto r = load_calibration("/nonexistent/demtrack/c.toml");
  ASSERT_EQ(r.errors.size(), 1u);
  EXPECT_EQ(r.errors[0].to_string(), "/nonexistent/demtrack/c.toml:0:0: cannot open file");
}

// A minimal valid file; the tests below break one thing each.
const char* const kValid = R"(format_version = 1
user = "alice"
written = "2026-12-13T06:30:00Z"
[body]
height = 1.7
[[imu]]
slot = "left_forearm_imu"
sensor = 0
segment_to_sensor = [1.0, 0.0, 0.0, 0.0]
heading = 0.5
calibrated = true
)";

std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::vector<std::string> errors_of(const std::string& text,
                                   const std::vector<fusion::ImuBinding>* bindings = nullptr) {
  const auto r = parse_calibration(text, "u.toml", bindings);
  EXPECT_EQ(r.calibration.has_value(), r.errors.empty());
  std::vector<std::string> out;
  for (const auto& e : r.errors) out.push_back(e.to_string());
  return out;
}

using Errors = std::vector<std::string>;

TEST(CalibrationFileErrors, ValidBaseParses) {
  EXPECT_EQ(errors_of(kValid), Errors{});
  const auto r = parse_calibration(kValid, "u.toml");
  ASSERT_TRUE(r.calibration);
  EXPECT_EQ(r.calibration->body.height, 1.7);
  EXPECT_EQ(r.calibration->imus.at(0).calibration.heading, 0.5);
}

TEST(CalibrationFileErrors, UnknownKeys) {
  EXPECT_EQ(errors_of(replaced(kValid, "heading = 0.5\n", "heading = 0.5\noffset = 2\n")),
            Errors{"u.toml:11:1: key 'imu[0].offset': unknown key; expected one of: slot, sensor, "
                   "segment_to_sensor, heading, calibrated"});
  EXPECT_EQ(errors_of(replaced(kValid, "user =", "colour = 1\nuser =")),
            Errors{"u.toml:2:1: key 'colour': unknown key; expected one of: format_version, user, "
                   "written, body, imu, glove"});
}

TEST(CalibrationFileErrors, NonUnitQuaternion) {
  EXPECT_EQ(errors_of(replaced(kValid, "[1.0, 0.0, 0.0, 0.0]", "[1.0, 0.1, 0.0, 0.0]")),
            Errors{"u.toml:9:21: key 'imu[0].segment_to_sensor': expected a unit quaternion, "
                   "found norm 1.00498756"});
  EXPECT_EQ(errors_of(replaced(kValid, "[1.0, 0.0, 0.0, 0.0]", "[1.0, 0.0, 0.0]")),
            Errors{"u.toml:9:21: key 'imu[0].segment_to_sensor': expected 4 numbers [w, x, y, z], "
                   "found 3"});
}

TEST(CalibrationFileErrors, NanAndInfinity) {
  EXPECT_EQ(errors_of(replaced(kValid, "heading = 0.5", "heading = nan")),
            Errors{"u.toml:10:11: key 'imu[0].heading': expected a finite number, found nan"});
  EXPECT_EQ(errors_of(replaced(kValid, "[1.0, 0.0,", "[1.0, inf,")),
            Errors{"u.toml:9:27: key 'imu[0].segment_to_sensor[1]': expected a finite number, "
                   "found inf"});
  EXPECT_EQ(errors_of(replaced(kValid, "height = 1.7", "height = -inf")),
            Errors{"u.toml:5:10: key 'body.height': expected a finite number, found -inf"});
}

TEST(CalibrationFileErrors, MissingAndWrongTypes) {
  EXPECT_EQ(errors_of(replaced(kValid, "calibrated = true\n", "")),
            Errors{"u.toml:6:1: key 'imu[0].calibrated': missing; expected true or false"});
  EXPECT_EQ(errors_of(replaced(kValid, "sensor = 0", "sensor = \"0\"")),
            Errors{"u.toml:8:10: key 'imu[0].sensor': expected an integer 0..255, found a string"});
  EXPECT_EQ(errors_of(replaced(kValid, "slot = \"left_forearm_imu\"", "slot = \"\"")),
            Errors{"u.toml:7:8: key 'imu[0].slot': expected a slot name, found an empty string"});
  EXPECT_EQ(errors_of("format_version = 1\nuser = \"a\"\nwritten = \"2026-12-13T06:30:00Z\"\n"
                      "imu = [3]\n[body]\nheight = 1.7\n"),
            Errors{"u.toml:4:8: key 'imu[0]': expected a table, found an integer"});
  EXPECT_EQ(errors_of(replaced(kValid, "heading = 0.5", "heading = 4.0")),
            Errors{"u.toml:10:11: key 'imu[0].heading': expected an angle in [-pi, pi] rad, found "
                   "4.0"});
}

TEST(CalibrationFileErrors, VersionAndTime) {
  EXPECT_EQ(errors_of(replaced(kValid, "format_version = 1", "format_version = 2")),
            Errors{"u.toml:1:18: key 'format_version': expected an integer 1..1, found 2"});
  EXPECT_EQ(errors_of(replaced(kValid, "2026-12-13T06:30:00Z", "yesterday")),
            Errors{"u.toml:3:11: key 'written': expected a UTC time \"YYYY-MM-DDTHH:MM:SSZ\", "
                   "found \"yesterday\""});
}

TEST(CalibrationFileErrors, ImplausibleBody) {
  const auto errs = errors_of(replaced(kValid, "height = 1.7", "height = 7.0"));
  ASSERT_EQ(errs.size(), 1u);
  EXPECT_EQ(errs[0].rfind("u.toml:4:1: key 'body': ", 0), 0u) << errs[0];
  EXPECT_NE(errs[0].find("height"), std::string::npos) << errs[0];
}

TEST(CalibrationFileErrors, DuplicateAndUnknownBindings) {
  const std::string imu = std::string(kValid).substr(std::string(kValid).find("[[imu]]"));
  EXPECT_EQ(
      errors_of(std::string(kValid) + imu),
      Errors{"u.toml:12:1: key 'imu[1]': duplicate entry for slot 'left_forearm_imu' sensor 0"});

  std::vector<fusion::ImuBinding> bindings(1);
  bindings[0].device_id = "left_forearm_imu";
  EXPECT_EQ(errors_of(kValid, &bindings), Errors{});
  bindings[0].sensor = 1;
  EXPECT_EQ(errors_of(kValid, &bindings),
            Errors{"u.toml:6:1: key 'imu[0]': slot 'left_forearm_imu' sensor 0 is not an IMU "
                   "binding of this configuration"});
}

TEST(CalibrationFileErrors, TruncatedFile) {
  const std::string text = kValid;
  const auto errs = errors_of(text.substr(0, text.find("0.0, 0.0, 0.0]")));
  ASSERT_EQ(errs.size(), 1u);
  EXPECT_EQ(errs[0].rfind("u.toml:9:", 0), 0u) << errs[0];
  EXPECT_NE(errs[0].find("TOML syntax"), std::string::npos) << errs[0];
}

TEST(CalibrationFileErrors, BrokenGloveCalibration) {
  const std::string base = std::string(kValid) + "[glove.right]\ncalibration = \"\"\"\n";
  EXPECT_EQ(
      errors_of(base + "thumb_near coupling=0 0:0.1 1:1.2\nknuckle coupling=0 0:0 1:1\n\"\"\"\n"),
      Errors{"u.toml:15:1: key 'glove.right.calibration': glove calibration line 2: "
             "unknown sensor 'knuckle'"});
  EXPECT_EQ(
      errors_of(base +
                "thumb_near coupling=0 0:0.1 1:1.2\nthumb_far coupling=nan 0:0 1:1\n\"\"\"\n"),
      Errors{"u.toml:15:1: key 'glove.right.calibration': line 2: coupling 'nan' is not "
             "finite"});
  EXPECT_EQ(errors_of(std::string(kValid) + "[glove.middle]\n"),
            Errors{"u.toml:12:8: key 'glove.middle': unknown key; expected one of: left, right"});
}

TEST(CalibrationFile, AppliesToAFuserAndCapturesBack) {
  fusion::FuserConfig config;
  fusion::ImuBinding b;
  b.device_id = "left_forearm_imu";
  b.segment = skel::joint(skel::BodyJoint::left_forearm);
  config.imus.push_back(b);
  b.device_id = "right_hand_imu";
  b.sensor = 3;
  b.segment = skel::joint(skel::Side::right, skel::HandJoint::wrist);
  config.imus.push_back(b);
  config.gloves.push_back({"right_glove", skel::Side::right});
  fusion::Fuser fuser(config);

  const UserCalibration c = sample_calibration();
  ASSERT_FALSE(apply_calibration(c, fuser).has_value());
  EXPECT_EQ(fuser.body_calibration().imus[0].segment_to_sensor.coeffs(),
            c.imus[0].calibration.segment_to_sensor.coeffs());
  EXPECT_EQ(fuser.body_calibration().imus[0].heading, c.imus[0].calibration.heading);
  EXPECT_TRUE(fuser.glove_calibration(skel::Side::right).calibrated());
  EXPECT_FALSE(fuser.glove_calibration(skel::Side::left).calibrated());

  UserCalibration back = capture_calibration(fuser, c.user);
  back.written = c.written;
  back.body = c.body;  // the fuser's own measurements differ; compared separately
  expect_same(c, back);
  EXPECT_EQ(capture_calibration(fuser, "x").body.height, config.body.height);

  // A file for another station layout is refused as a whole.
  UserCalibration other = c;
  other.imus[1].slot = "left_hand_imu";
  const auto err = apply_calibration(other, fuser);
  ASSERT_TRUE(err.has_value());
  EXPECT_EQ(*err,
            "calibration names IMU bindings this configuration lacks: left_hand_imu sensor 3");
}

}  // namespace
}  // namespace demtrack
