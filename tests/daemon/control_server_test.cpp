// The control socket: one request line in, the handler's answer out;
// owner-only; requests that are too long, or never come, are refused and
// counted, and the server goes on answering.
#include "daemon/status/control_server.hpp"

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <string>

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;

class ControlServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("demtrack-control-" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    path_ = (dir_ / "c.sock").string();
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::unique_ptr<ControlServer> start() {
    std::string error;
    auto s = ControlServer::start(
        path_,
        [this](std::string_view r) {
          return seen_ += std::string(r) + ";", "ok " + std::string(r);
        },
        error);
    EXPECT_TRUE(s) << error;
    return s;
  }
  // Connects and sends `bytes` raw; the whole answer.
  std::string raw(const std::string& bytes) const {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::memcpy(a.sun_path, path_.data(), path_.size());
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
      ::close(fd);
      return "(no connection)";
    }
    if (!bytes.empty()) (void)::send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
    std::string out;
    char buf[512];
    for (ssize_t n = 0; (n = ::read(fd, buf, sizeof buf)) > 0;)
      out.append(buf, static_cast<std::size_t>(n));
    ::close(fd);
    return out;
  }
  fs::path dir_;
  std::string path_;
  std::string seen_;
};

TEST(ControlSocketPath, SitsBesideTheStatusSocket) {
  EXPECT_EQ(control_socket_path("/run/user/1000/demtrackd.sock"),
            "/run/user/1000/demtrackd-control.sock");
  EXPECT_EQ(control_socket_path("/tmp/status"), "/tmp/status-control");
}

TEST_F(ControlServerTest, AnswersEachRequestLineWithTheHandlersAnswer) {
  auto s = start();
  std::string error;
  EXPECT_EQ(send_control_request(path_, "calibrate standard", error).value_or(error),
            "ok calibrate standard");
  EXPECT_EQ(send_control_request(path_, "calibration", error).value_or(error), "ok calibration");
  EXPECT_EQ(seen_, "calibrate standard;calibration;");
  EXPECT_EQ(s->answered(), 2u);
  struct stat st {};
  ASSERT_EQ(::stat(path_.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u);  // the daemon's own user only
}

TEST_F(ControlServerTest, RefusesATooLongOrMissingRequestAndGoesOn) {
  auto s = start();
  EXPECT_EQ(raw(std::string(300, 'x')).rfind("refused ", 0), 0u);
  EXPECT_EQ(raw("").rfind("refused ", 0), 0u);  // nothing sent within the second
  EXPECT_EQ(s->refused(), 2u);
  EXPECT_TRUE(seen_.empty());
  std::string error;
  EXPECT_EQ(send_control_request(path_, "calibration", error).value_or(error), "ok calibration");
}

TEST_F(ControlServerTest, ANewServerReplacesAStaleSocketButNotALiveOne) {
  {
    auto s = start();
    std::string error;
    EXPECT_FALSE(ControlServer::start(
        path_, [](std::string_view) { return ""; }, error));
    EXPECT_NE(error.find("another demtrackd"), std::string::npos) << error;
  }
  EXPECT_FALSE(fs::exists(path_));  // stop() removed it
  // A socket file nobody listens at: what a killed daemon leaves.
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un a{};
  a.sun_family = AF_UNIX;
  std::memcpy(a.sun_path, path_.data(), path_.size());
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
  ::close(fd);
  ASSERT_TRUE(fs::exists(path_));
  auto again = start();
  ASSERT_TRUE(again);
  std::string error;
  EXPECT_EQ(send_control_request(path_, "calibration", error).value_or(error), "ok calibration");
}

TEST_F(ControlServerTest, NoServerIsAClearError) {
  std::string error;
  EXPECT_FALSE(send_control_request(path_, "calibration", error));
  EXPECT_NE(error.find("no demtrackd takes control requests at"), std::string::npos) << error;
}

}  // namespace
}  // namespace demtrack::daemon
