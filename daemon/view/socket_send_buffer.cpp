#include "daemon/view/socket_send_buffer.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

namespace demtrack::daemon {

namespace {

// The port and the numeric address of a socket address.
bool describe(const sockaddr_storage& a, std::string& address, std::uint16_t& port) {
  char buf[INET6_ADDRSTRLEN] = {};
  if (a.ss_family == AF_INET) {
    const auto* v4 = reinterpret_cast<const sockaddr_in*>(&a);
    if (::inet_ntop(AF_INET, &v4->sin_addr, buf, sizeof buf) == nullptr) return false;
    port = ntohs(v4->sin_port);
  } else if (a.ss_family == AF_INET6) {
    const auto* v6 = reinterpret_cast<const sockaddr_in6*>(&a);
    if (::inet_ntop(AF_INET6, &v6->sin6_addr, buf, sizeof buf) == nullptr) return false;
    port = ntohs(v6->sin6_port);
  } else {
    return false;
  }
  address = buf;
  return true;
}

}  // namespace

bool limit_send_buffer(std::uint16_t local_port, const std::string& peer_address,
                       std::uint16_t peer_port, int bytes) {
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/proc/self/fd", ec)) {
    int fd = -1;
    try {
      fd = std::stoi(entry.path().filename().string());
    } catch (...) {
      continue;
    }
    // Another thread may close this descriptor and a new file take its
    // number at any time: work on a duplicate, which keeps the socket it
    // names for as long as we look at it, and check that one.
    const int own = ::fcntl(fd, F_DUPFD_CLOEXEC, 0);
    if (own < 0) continue;
    struct stat st {};
    bool done = false;
    bool ok = false;
    if (::fstat(own, &st) == 0 && S_ISSOCK(st.st_mode)) {
      sockaddr_storage local{}, peer{};
      socklen_t ll = sizeof local, pl = sizeof peer;
      std::string la, pa;
      std::uint16_t lp = 0, pp = 0;
      if (::getsockname(own, reinterpret_cast<sockaddr*>(&local), &ll) == 0 &&
          ::getpeername(own, reinterpret_cast<sockaddr*>(&peer), &pl) == 0 &&
          describe(local, la, lp) && describe(peer, pa, pp) && lp == local_port &&
          pp == peer_port && pa == peer_address) {
        done = true;
        ok = ::setsockopt(own, SOL_SOCKET, SO_SNDBUF, &bytes, sizeof bytes) == 0;
      }
    }
    ::close(own);
    if (done) return ok;
  }
  return false;
}

}  // namespace demtrack::daemon
