// DatagramSocket::send_batch: a frame's parts leave in order in one call,
// whole; a receiver that is not there yet makes every part a counted
// failure with the reason, and is picked up once it binds.
#include "daemon/outputs/datagram_socket.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

namespace demtrack::daemon {
namespace {

// A bound Unix datagram socket under a fresh temporary path.
class Receiver {
 public:
  explicit Receiver(const std::string& path) : path_(path) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::memcpy(a.sun_path, path.data(), path.size());
    bound_ = fd_ >= 0 && ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  }
  ~Receiver() {
    if (fd_ >= 0) ::close(fd_);
    std::filesystem::remove(path_);
  }
  Receiver(const Receiver&) = delete;
  Receiver& operator=(const Receiver&) = delete;
  bool bound() const { return bound_; }
  // The next datagram, without waiting (empty if none).
  std::vector<std::uint8_t> next() {
    std::vector<std::uint8_t> buf(70000);
    const ssize_t n = ::recv(fd_, buf.data(), buf.size(), MSG_DONTWAIT);
    buf.resize(n > 0 ? static_cast<std::size_t>(n) : 0);
    return buf;
  }

 private:
  std::string path_;
  int fd_ = -1;
  bool bound_ = false;
};

std::string temp_path(const char* name) {
  return (std::filesystem::temp_directory_path() /
          (std::string("demtrack-") + name + "-" + std::to_string(::getpid())))
      .string();
}

TEST(DatagramSocket, ABatchArrivesWholeAndInOrder) {
  const std::string path = temp_path("batch");
  Receiver rx(path);
  ASSERT_TRUE(rx.bound());
  std::string error;
  auto s = DatagramSocket::unix_path(path, error);
  ASSERT_TRUE(s) << error;
  std::vector<std::vector<std::uint8_t>> parts;
  for (std::uint8_t i = 0; i < 11; ++i) parts.emplace_back(100 + 37 * i, i);
  std::vector<std::span<const std::uint8_t>> spans(parts.begin(), parts.end());
  const auto r = s->send_batch(spans, error);
  EXPECT_EQ(r.sent, parts.size());
  EXPECT_EQ(r.failed, 0U);
  std::size_t bytes = 0;
  for (const auto& p : parts) {
    bytes += p.size();
    EXPECT_EQ(rx.next(), p);
  }
  EXPECT_EQ(r.bytes, bytes);
  EXPECT_TRUE(rx.next().empty());
}

TEST(DatagramSocket, NoReceiverYetIsCountedThenPickedUp) {
  const std::string path = temp_path("late");
  std::filesystem::remove(path);
  std::string error;
  auto s = DatagramSocket::unix_path(path, error);
  ASSERT_TRUE(s) << error;
  const std::vector<std::uint8_t> a(10, 1), b(20, 2);
  const std::vector<std::span<const std::uint8_t>> spans = {a, b};
  const auto missing = s->send_batch(spans, error);
  // Nobody listens yet: refused, a state rather than an error.
  EXPECT_EQ(missing.sent, 0U);
  EXPECT_EQ(missing.refused, 2U);
  EXPECT_EQ(missing.failed, 0U);
  Receiver rx(path);
  ASSERT_TRUE(rx.bound());
  const auto later = s->send_batch(spans, error);
  EXPECT_EQ(later.sent, 2U);
  EXPECT_EQ(rx.next(), a);
  EXPECT_EQ(rx.next(), b);
}

TEST(DatagramSocket, UdpWithoutAReceiverIsRefusedNotFailed) {
  // A bound, then closed, port on loopback: nothing listens there.
  const int probe = ::socket(AF_INET, SOCK_DGRAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(probe, reinterpret_cast<sockaddr*>(&a), sizeof a), 0);
  socklen_t len = sizeof a;
  ::getsockname(probe, reinterpret_cast<sockaddr*>(&a), &len);
  ::close(probe);
  std::string error;
  auto s = DatagramSocket::udp("127.0.0.1", ntohs(a.sin_port), error);
  ASSERT_TRUE(s) << error;
  const std::vector<std::uint8_t> d(8, 7);
  const std::vector<std::span<const std::uint8_t>> one = {d};
  std::size_t refused = 0, failed = 0;
  for (int i = 0; i < 10; ++i) {
    const auto r = s->send_batch(one, error);
    refused += r.refused;
    failed += r.failed;
  }
  EXPECT_GT(refused, 0U);  // the ICMP port unreachable of an earlier send
  EXPECT_EQ(failed, 0U) << error;
}

TEST(DatagramSocket, AnEmptyBatchSendsNothing) {
  std::string error;
  auto s = DatagramSocket::udp("127.0.0.1", 9, error);
  ASSERT_TRUE(s) << error;
  const auto r = s->send_batch({}, error);
  EXPECT_EQ(r.sent + r.failed + r.bytes, 0U);
}

}  // namespace
}  // namespace demtrack::daemon
