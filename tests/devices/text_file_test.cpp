// The capped reader every text input goes through (devices/text_file.hpp):
// regular files only, never past the cap, never blocking on a FIFO.
#include "devices/text_file.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "devices/dbc/dbc_parser.hpp"
#include "devices/pipeline/calibration_file.hpp"
#include "devices/profiles/device_profile.hpp"

namespace demtrack {
namespace {

namespace fs = std::filesystem;

class TextFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("demtrack-text-file-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
  }
  fs::path dir_;
};

TEST_F(TextFile, ReadsARegularFileUpToTheCap) {
  const std::string path = write("ten.txt", "0123456789");
  std::string error;
  EXPECT_EQ(read_text_file(path, 10, error), "0123456789");
  EXPECT_EQ(error, "");
  EXPECT_EQ(read_text_file(write("empty.txt", ""), 10, error), "");
}

TEST_F(TextFile, RefusesAFileOverTheCap) {
  const std::string path = write("eleven.txt", "0123456789a");
  std::string error;
  EXPECT_FALSE(read_text_file(path, 10, error));
  EXPECT_EQ(error, "larger than 10 bytes (11 bytes)");
  EXPECT_FALSE(read_text_file(write("big.txt", std::string(kMiB + 1, 'x')), kMiB, error));
  EXPECT_EQ(error, "larger than 1 MiB (1048577 bytes)");
}

TEST_F(TextFile, RefusesWhatIsNotARegularFile) {
  std::string error;
  EXPECT_FALSE(read_text_file(dir_.string(), kMiB, error));
  EXPECT_EQ(error, "not a regular file (a directory)");
  // Would never end without the check.
  EXPECT_FALSE(read_text_file("/dev/zero", kMiB, error));
  EXPECT_EQ(error, "not a regular file (a character device)");
  // Would block in open() waiting for a writer without O_NONBLOCK.
  const std::string fifo = (dir_ / "fifo").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  EXPECT_FALSE(read_text_file(fifo, kMiB, error));
  EXPECT_EQ(error, "not a regular file (a FIFO)");
}

TEST_F(TextFile, MissingFile) {
  std::string error;
  EXPECT_FALSE(read_text_file((dir_ / "absent").string(), kMiB, error));
  EXPECT_EQ(error, "cannot open file");
}

TEST(ByteSizeText, WholeMebibytesOrBytes) {
  EXPECT_EQ(byte_size_text(kMiB), "1 MiB");
  EXPECT_EQ(byte_size_text(kMaxDbcFileBytes), "16 MiB");
  EXPECT_EQ(byte_size_text(1000), "1000 bytes");
}

// Profiles, calibration files and DBC databases all read through it.
TEST_F(TextFile, EveryLoaderRefusesADirectory) {
  const std::string d = dir_.string();
  const std::string want = d + ":0:0: not a regular file (a directory)";
  const auto profile = load_profile(d);
  ASSERT_EQ(profile.errors.size(), 1U);
  EXPECT_EQ(profile.errors[0].to_string(), want);
  const auto calibration = load_calibration(d, nullptr);
  ASSERT_EQ(calibration.errors.size(), 1U);
  EXPECT_EQ(calibration.errors[0].to_string(), want);
  const auto dbc = dbc::parse_file(d);
  ASSERT_TRUE(dbc.error);
  EXPECT_EQ(dbc.error->to_string(), want);
}

TEST_F(TextFile, TheDbcCapIsLargerThanTheSettingsCap) {
  // 2 MiB of comments: too large for a settings file, fine for a DBC.
  const std::string path = write("big.dbc", "VERSION \"\"\n" + std::string(2 * kMiB, ' '));
  const auto dbc = dbc::parse_file(path);
  EXPECT_FALSE(dbc.error && dbc.error->message.find("larger than") != std::string::npos);
  const auto profile = load_profile(path);
  ASSERT_EQ(profile.errors.size(), 1U);
  EXPECT_EQ(profile.errors[0].to_string(), path + ":0:0: larger than 1 MiB (2097163 bytes)");
}

}  // namespace
}  // namespace demtrack
