// The status socket: round trip over a temporary socket, the socket
// file's mode and removal, stale sockets replaced, live ones refused.
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "daemon/cli/status_command.hpp"
#include "daemon/status/status_json.hpp"
#include "daemon/status/status_server.hpp"
#include "status_test_support.hpp"

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;

class StatusServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/demtrack-status-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir_ = tmpl;
    path_ = dir_ + "/d.sock";
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string dir_, path_;
};

TEST_F(StatusServerTest, ServesTheLatestDocumentToEveryConnection) {
  std::string error;
  auto server = StatusServer::start(path_, error);
  ASSERT_TRUE(server) << error;
  auto doc = fetch_status(path_, error);
  ASSERT_TRUE(doc) << error;
  EXPECT_EQ(*doc, "{}");  // before the first publish

  const std::string json = to_json(test::sample_status());
  server->publish(json);
  for (int i = 0; i < 3; ++i) {
    doc = fetch_status(path_, error);
    ASSERT_TRUE(doc) << error;
    EXPECT_EQ(*doc, json);
  }
  StationStatus changed = test::sample_status();
  changed.frames = 1;
  server->publish(to_json(changed));
  doc = fetch_status(path_, error);
  ASSERT_TRUE(doc);
  const auto back = parse_status_json(*doc, error);
  ASSERT_TRUE(back) << error;
  EXPECT_EQ(back->frames, 1u);
  EXPECT_EQ(server->served(), 5u);
}

TEST_F(StatusServerTest, LargeDocumentArrivesWhole) {
  std::string error;
  auto server = StatusServer::start(path_, error);
  ASSERT_TRUE(server) << error;
  StationStatus s = test::sample_status();
  for (int i = 0; i < 2000; ++i) s.devices.push_back(s.devices[0]);  // ~0.6 MB
  const std::string json = to_json(s);
  ASSERT_GT(json.size(), 300'000u);
  server->publish(json);
  const auto doc = fetch_status(path_, error);
  ASSERT_TRUE(doc) << error;
  EXPECT_EQ(*doc, json);
}

TEST_F(StatusServerTest, SocketIsGroupReadableAndRemovedOnStop) {
  std::string error;
  auto server = StatusServer::start(path_, error);
  ASSERT_TRUE(server) << error;
  struct stat st {};
  ASSERT_EQ(::stat(path_.c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(st.st_mode & 0777, 0660u);
  server->stop();
  EXPECT_FALSE(fs::exists(path_));
  server->stop();  // idempotent
  server.reset();
  EXPECT_FALSE(fetch_status(path_, error));
  EXPECT_EQ(error, "no daemon is serving status at '" + path_ + "' (No such file or directory)");
}

TEST_F(StatusServerTest, StaleSocketOfADeadDaemonIsReplaced) {
  // A bound socket nobody listens on any more: what a crashed daemon leaves.
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  std::strncpy(addr.sun_path, path_.c_str(), sizeof addr.sun_path - 1);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
  ::close(fd);
  ASSERT_TRUE(fs::exists(path_));
  std::string error;
  EXPECT_FALSE(fetch_status(path_, error));
  EXPECT_NE(error.find("Connection refused"), std::string::npos) << error;

  auto server = StatusServer::start(path_, error);
  ASSERT_TRUE(server) << error;
  server->publish("{\"source\":\"simulated\"}");
  const auto doc = fetch_status(path_, error);
  ASSERT_TRUE(doc) << error;
  EXPECT_EQ(*doc, "{\"source\":\"simulated\"}");
}

TEST_F(StatusServerTest, LiveDaemonIsNotStolenFrom) {
  std::string error;
  auto first = StatusServer::start(path_, error);
  ASSERT_TRUE(first) << error;
  auto second = StatusServer::start(path_, error);
  EXPECT_FALSE(second);
  EXPECT_EQ(error, "another demtrackd is already serving status at '" + path_ + "'");
  // The first still serves.
  EXPECT_TRUE(fetch_status(path_, error)) << error;
}

TEST_F(StatusServerTest, RefusesNonSocketsAndOverlongPaths) {
  { std::ofstream(path_) << "not a socket"; }
  std::string error;
  EXPECT_FALSE(StatusServer::start(path_, error));
  EXPECT_EQ(error, "status socket path '" + path_ +
                       "' exists and is not a socket; remove it or choose another");
  EXPECT_TRUE(fs::exists(path_)) << "never deletes a regular file";

  const std::string long_path = dir_ + "/" + std::string(120, 'x');
  EXPECT_FALSE(StatusServer::start(long_path, error));
  EXPECT_NE(error.find("longer than 107 bytes"), std::string::npos) << error;
}

TEST_F(StatusServerTest, ClientThatHangsUpDoesNotStopTheServer) {
  std::string error;
  auto server = StatusServer::start(path_, error);
  ASSERT_TRUE(server) << error;
  StationStatus s = test::sample_status();
  for (int i = 0; i < 4000; ++i) s.devices.push_back(s.devices[0]);  // more than a socket buffer
  server->publish(to_json(s));
  for (int i = 0; i < 3; ++i) {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path_.c_str(), sizeof addr.sun_path - 1);
    ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr), 0);
    ::close(fd);  // without reading
  }
  server->publish("{}");
  const auto doc = fetch_status(path_, error);
  ASSERT_TRUE(doc) << error;
  EXPECT_EQ(*doc, "{}");
}

TEST_F(StatusServerTest, StatusCommandPrintsTheViewOrRawJson) {
  std::string error;
  auto server = StatusServer::start(path_, error);
  ASSERT_TRUE(server) << error;
  const std::string json = to_json(test::sample_status());
  server->publish(json);
  std::ostringstream out, err;
  StatusCommandOptions o;
  o.socket = path_;
  EXPECT_EQ(run_status_command(o, out, err), 0) << err.str();
  EXPECT_NE(out.str().find("right_glove"), std::string::npos) << out.str();
  EXPECT_NE(out.str().find("calibration running 42%"), std::string::npos) << out.str();

  std::ostringstream raw;
  o.json = true;
  EXPECT_EQ(run_status_command(o, raw, err), 0);
  EXPECT_EQ(raw.str(), json + "\n");

  server->publish("{\"frames\":\"x\"}");
  std::ostringstream bad_out, bad_err;
  o.json = false;
  EXPECT_EQ(run_status_command(o, bad_out, bad_err), 1);
  EXPECT_EQ(bad_err.str(),
            "demtrack status: " + path_ + ": status 'frames': expected a whole number ≥ 0\n");

  server->stop();
  std::ostringstream none_out, none_err;
  EXPECT_EQ(run_status_command(o, none_out, none_err), 1);
  EXPECT_NE(none_err.str().find("no daemon is serving status at"), std::string::npos);
}

}  // namespace
}  // namespace demtrack::daemon
