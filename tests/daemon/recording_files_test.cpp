// Where recordings go (daemon/station/recording_files.hpp): session names
// in a folder, numbered names instead of truncation, OS errors by name,
// and the start-up recovery of a recording a crash cut short.
#include "daemon/station/recording_files.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_recover.hpp"
#include "sim/mcap/mcap_writer.hpp"

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;

std::string read_all(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

class RecordingFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("demtrack-recfiles-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir_, fs::perms::owner_all, ec);
    fs::remove_all(dir_, ec);
  }
  // A demtrack recording of `messages` messages in chunks of one message
  // each; `finish` false leaves it as a SIGKILL would (no summary, no footer).
  void write_recording(const fs::path& p, int messages, bool finish) {
    mcap::WriterOptions wo;
    wo.profile = "demtrack";
    std::string why;
    auto out = mcap::FileOutput::open(p.string(), why);
    ASSERT_TRUE(out) << why;
    mcap::MemoryOutput memory;
    {
      mcap::Writer w(memory, wo);
      const auto ch = w.add_channel(0, "/t", "raw");
      const std::vector<std::uint8_t> data = {1, 2, 3};
      for (int i = 0; i < messages; ++i) {
        w.write_message(ch, static_cast<std::uint32_t>(i), static_cast<std::uint64_t>(i), 0, data,
                        0);
        w.flush();
      }
      if (finish) w.close();
      const auto& b = memory.bytes();
      ASSERT_EQ(out->write(b), 0);
    }
  }
  fs::path dir_;
};

TEST_F(RecordingFiles, SessionNameIsStationAndUtcTime) {
  // 1'700'000'000 s after the epoch is 2023-11-14 22:13:20 UTC.
  EXPECT_EQ(session_file_name("lab-3", 1'700'000'000'123'456'789), "lab-3-20231114T221320Z.mcap");
  const std::string station = station_name();
  EXPECT_FALSE(station.empty());
  EXPECT_EQ(
      station.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-"),
      std::string::npos)
      << station;
}

TEST_F(RecordingFiles, NumberedNamesKeepTheExtension) {
  EXPECT_EQ(numbered_path("a/b.mcap", 1), "a/b-1.mcap");
  EXPECT_EQ(numbered_path("a/b.mcap", 12), "a/b-12.mcap");
  EXPECT_EQ(numbered_path("a/rec", 2), "a/rec-2");
  EXPECT_EQ(recovered_path_for("a/b.mcap"), "a/b.recovered.mcap");
}

TEST_F(RecordingFiles, FolderGetsOneFilePerSession) {
  const std::string folder = (dir_ / "recordings").string() + "/";  // created: it ends in '/'
  EXPECT_TRUE(is_folder_path(folder));
  const std::int64_t t = 1'700'000'000'000'000'000;
  auto a = open_recording_file(folder, "st", t);
  ASSERT_TRUE(a.output) << a.error;
  EXPECT_EQ(fs::path(a.path), dir_ / "recordings" / "st-20231114T221320Z.mcap");
  // The same second again (a quick restart): a numbered name, not the same file.
  auto b = open_recording_file((dir_ / "recordings").string(), "st", t);
  ASSERT_TRUE(b.output) << b.error;
  EXPECT_EQ(fs::path(b.path), dir_ / "recordings" / "st-20231114T221320Z-1.mcap");
}

TEST_F(RecordingFiles, AnExistingFileIsNeverTruncated) {
  const fs::path p = dir_ / "session.mcap";
  std::ofstream(p) << "what the trainee recorded yesterday";
  auto a = open_recording_file(p.string(), "st", 0);
  ASSERT_TRUE(a.output) << a.error;
  EXPECT_EQ(fs::path(a.path), dir_ / "session-1.mcap");
  auto b = open_recording_file(p.string(), "st", 0);
  ASSERT_TRUE(b.output) << b.error;
  EXPECT_EQ(fs::path(b.path), dir_ / "session-2.mcap");
  EXPECT_EQ(read_all(p), "what the trainee recorded yesterday");
  // FileOutput itself refuses too, and says which OS error.
  std::string why;
  EXPECT_FALSE(mcap::FileOutput::open(p.string(), why, mcap::OpenMode::create_new));
  EXPECT_NE(why.find("File exists (EEXIST)"), std::string::npos) << why;
}

TEST_F(RecordingFiles, MissingFolderNamesEnoent) {
  const auto r = open_recording_file((dir_ / "missing" / "session.mcap").string(), "st", 0);
  EXPECT_FALSE(r.output);
  EXPECT_EQ(r.sys_errno, ENOENT);
  EXPECT_NE(r.error.find("No such file or directory (ENOENT)"), std::string::npos) << r.error;
  const auto f = open_recording_file((dir_ / "missing" / "deeper").string() + "/", "st", 0);
  EXPECT_FALSE(f.output);
  EXPECT_NE(f.error.find("cannot create the recording folder"), std::string::npos) << f.error;
  EXPECT_NE(f.error.find("(ENOENT)"), std::string::npos) << f.error;
}

TEST_F(RecordingFiles, FileBeingWrittenIsInUse) {
  const fs::path p = dir_ / "live.mcap";
  auto r = open_recording_file(p.string(), "st", 0);
  ASSERT_TRUE(r.output) << r.error;
  EXPECT_TRUE(mcap::file_in_use(p.string()));
  r.output.reset();
  EXPECT_FALSE(mcap::file_in_use(p.string()));
}

TEST_F(RecordingFiles, UnfinishedRecordingsOfThisStationAreRecoveredBesideThemselves) {
  write_recording(dir_ / "st-20231114T221320Z.mcap", 5, /*finish=*/false);  // killed
  write_recording(dir_ / "st-20231114T231320Z.mcap", 3, /*finish=*/true);   // finished
  write_recording(dir_ / "other-20231114T221320Z.mcap", 4, false);          // another station
  std::ofstream(dir_ / "st-notes.mcap") << "not MCAP at all";
  const auto cut_size = fs::file_size(dir_ / "st-20231114T221320Z.mcap");

  const auto found = recover_unfinished(dir_.string(), "st");
  ASSERT_EQ(found.size(), 1U);
  EXPECT_TRUE(found[0].recovered) << found[0].error;
  EXPECT_EQ(fs::path(found[0].path), dir_ / "st-20231114T221320Z.mcap");
  EXPECT_EQ(found[0].messages, 5U);
  EXPECT_EQ(found[0].bytes, cut_size);
  const fs::path rebuilt = dir_ / "st-20231114T221320Z.recovered.mcap";
  EXPECT_EQ(fs::path(found[0].recovered_path), rebuilt);
  const mcap::Reader r = mcap::Reader::open_file(rebuilt.string());
  EXPECT_TRUE(r.ok()) << r.first_error();
  EXPECT_EQ(r.read_all().size(), 5U);
  // The cut original is kept as it was; the other station's is not ours.
  EXPECT_EQ(fs::file_size(dir_ / "st-20231114T221320Z.mcap"), cut_size);
  EXPECT_FALSE(fs::exists(dir_ / "other-20231114T221320Z.recovered.mcap"));
  EXPECT_FALSE(fs::exists(dir_ / "st-20231114T231320Z.recovered.mcap"));
  // The next start finds nothing left to do.
  EXPECT_TRUE(recover_unfinished(dir_.string(), "st").empty());
}

TEST_F(RecordingFiles, FileNameModeRecoversItsNumberedVariants) {
  write_recording(dir_ / "session-2.mcap", 2, false);
  write_recording(dir_ / "sessions.mcap", 2, false);  // a different name
  const auto found = recover_unfinished((dir_ / "session.mcap").string(), "st");
  ASSERT_EQ(found.size(), 1U);
  EXPECT_EQ(fs::path(found[0].path), dir_ / "session-2.mcap");
  EXPECT_TRUE(found[0].recovered) << found[0].error;
}

TEST_F(RecordingFiles, FinishedFileIsRecognised) {
  write_recording(dir_ / "a.mcap", 2, true);
  write_recording(dir_ / "b.mcap", 2, false);
  const auto a = mcap::inspect_file_ends((dir_ / "a.mcap").string());
  const auto b = mcap::inspect_file_ends((dir_ / "b.mcap").string());
  EXPECT_TRUE(a.mcap && b.mcap);
  EXPECT_EQ(a.profile, "demtrack");
  EXPECT_TRUE(a.finished);
  EXPECT_FALSE(b.finished);
  const auto none = mcap::inspect_file_ends((dir_ / "c.mcap").string());
  EXPECT_FALSE(none.readable);
  EXPECT_NE(none.error.find("(ENOENT)"), std::string::npos) << none.error;
}

}  // namespace
}  // namespace demtrack::daemon
