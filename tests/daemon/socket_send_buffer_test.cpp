// limit_send_buffer (daemon/view/socket_send_buffer.hpp): finds an accepted
// TCP connection by its two ends and bounds its send buffer; nothing else.
#include "daemon/view/socket_send_buffer.hpp"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

namespace demtrack::daemon {
namespace {

std::uint16_t port_of(int fd, bool peer) {
  sockaddr_in a{};
  socklen_t len = sizeof a;
  if (peer)
    ::getpeername(fd, reinterpret_cast<sockaddr*>(&a), &len);
  else
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len);
  return ntohs(a.sin_port);
}

int send_buffer(int fd) {
  int v = 0;
  socklen_t len = sizeof v;
  ::getsockopt(fd, SOL_SOCKET, SO_SNDBUF, &v, &len);
  return v;
}

TEST(SocketSendBuffer, BoundsTheAcceptedConnectionItNamesOnly) {
  const int listener = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(listener, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::listen(listener, 4), 0);
  const std::uint16_t port = port_of(listener, false);
  a.sin_port = htons(port);
  const int one = ::socket(AF_INET, SOCK_STREAM, 0);
  const int two = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_EQ(::connect(one, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
  ASSERT_EQ(::connect(two, reinterpret_cast<const sockaddr*>(&a), sizeof a), 0);
  const int accepted_one = ::accept(listener, nullptr, nullptr);
  const int accepted_two = ::accept(listener, nullptr, nullptr);
  ASSERT_GE(accepted_one, 0);
  ASSERT_GE(accepted_two, 0);
  const int before = send_buffer(accepted_two);

  EXPECT_TRUE(limit_send_buffer(port, "127.0.0.1", port_of(accepted_one, true), 32 * 1024));
  EXPECT_EQ(send_buffer(accepted_one), 2 * 32 * 1024)
      << "Linux doubles the value for its bookkeeping";
  EXPECT_EQ(send_buffer(accepted_two), before) << "the other connection is left alone";
  EXPECT_FALSE(limit_send_buffer(port, "127.0.0.1", 1, 32 * 1024)) << "no such peer";
  EXPECT_FALSE(limit_send_buffer(port, "10.0.0.1", port_of(accepted_one, true), 32 * 1024));
  for (const int fd : {listener, one, two, accepted_one, accepted_two}) ::close(fd);
}

}  // namespace
}  // namespace demtrack::daemon
