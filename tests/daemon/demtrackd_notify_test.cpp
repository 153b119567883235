// demtrackd under systemd's Type=notify (packaging/systemd/demtrackd.service):
// the real program with $NOTIFY_SOCKET and $WATCHDOG_USEC pointing at a
// socket of the test sends READY=1 with a STATUS= line once it runs,
// WATCHDOG=1 pings from the pipeline thread, STATUS= updates, and
// STOPPING=1 last.
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include "daemon/process/service_notify.hpp"
#include "subprocess_test_support.hpp"

#ifndef DEMTRACKD_PATH
#error "DEMTRACKD_PATH (the demtrackd binary) comes from tests/daemon/CMakeLists.txt"
#endif

namespace demtrack::daemon {
namespace {

namespace fs = std::filesystem;

TEST(DemtrackdNotify, ReadyStatusWatchdogAndStopping) {
  if (!service_notify_supported()) GTEST_SKIP() << "built without libsystemd";
  const fs::path dir =
      fs::temp_directory_path() / ("demtrackd-notify-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string socket_path = (dir / "notify.sock").string();
  const int fd = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  ASSERT_LT(socket_path.size(), sizeof addr.sun_path);
  std::memcpy(addr.sun_path, socket_path.c_str(), socket_path.size());
  ASSERT_EQ(::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr), 0);

  const std::string config = (dir / "station.toml").string();
  std::ofstream(config) << "[source]\nkind = \"simulated\"\n\n[status]\nsocket = \""
                        << (dir / "status.sock").string() << "\"\nterminal = false\n";
  // Read as they come, like systemd: an AF_UNIX datagram socket queues only
  // a few (net.unix.max_dgram_qlen, 10), then the sender waits.
  std::vector<std::string> messages;
  std::atomic<bool> done{false};
  std::thread reader([&] {
    char buf[4096];
    for (;;) {
      pollfd p{fd, POLLIN, 0};
      const bool ready = ::poll(&p, 1, 10) > 0;
      if (!ready && done.load()) return;
      if (!ready) continue;
      const ssize_t n = ::recv(fd, buf, sizeof buf, 0);
      if (n > 0) messages.emplace_back(buf, static_cast<std::size_t>(n));
    }
  });
  // The environment systemd gives the daemon; 100 ms: a ping every 50 ms.
  const auto r = test::run_program(
      {DEMTRACKD_PATH, "-c", config, "--no-status-view", "--duration", "1", "--log-level", "info"},
      {"NOTIFY_SOCKET=" + socket_path, "WATCHDOG_USEC=100000"});
  done.store(true);
  reader.join();
  ::close(fd);
  fs::remove_all(dir);

  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("watchdog: the pipeline thread pings every 50 ms"), std::string::npos)
      << r.err;
  // The pipeline thread pings from its start, before and after the rest.
  EXPECT_GE(std::count(messages.begin(), messages.end(), "WATCHDOG=1"), 1);
  std::vector<std::string> others;
  std::copy_if(messages.begin(), messages.end(), std::back_inserter(others),
               [](const std::string& m) { return m != "WATCHDOG=1"; });
  ASSERT_GE(others.size(), 3U);
  EXPECT_EQ(others.front().rfind("READY=1\nSTATUS=", 0), 0U) << others.front();
  EXPECT_NE(others.front().find("devices streaming"), std::string::npos) << others.front();
  EXPECT_EQ(others.back(), "STOPPING=1");
  for (std::size_t i = 1; i + 1 < others.size(); ++i)
    EXPECT_EQ(others[i].rfind("STATUS=", 0), 0U) << others[i];
}

}  // namespace
}  // namespace demtrack::daemon
