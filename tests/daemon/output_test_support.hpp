// Shared by the output tests: a loopback UDP receiver on an ephemeral
// port, and frames with known, random local rotations.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <optional>
#include <random>
#include <vector>

#include "fusion/dem.hpp"
#include "fusion/frame.hpp"
#include "fusion/skeleton.hpp"

namespace demtrack::daemon::test {

class UdpReceiver {
 public:
  UdpReceiver() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    // A failed bind shows as port 0 below, to which every send fails.
    (void)::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a));
    int big = 4 << 20;  // keep every datagram of a test burst
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &big, sizeof(big));
    socklen_t len = sizeof(a);
    ::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  }
  ~UdpReceiver() { ::close(fd_); }
  UdpReceiver(const UdpReceiver&) = delete;
  UdpReceiver& operator=(const UdpReceiver&) = delete;

  std::uint16_t port() const { return port_; }
  int fd() const { return fd_; }

  /// The next datagram, or nullopt after `timeout_ms` without one.
  std::optional<std::vector<std::uint8_t>> receive(int timeout_ms = 200) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) <= 0) return std::nullopt;
    std::vector<std::uint8_t> buf(65536);
    const ssize_t n = ::recv(fd_, buf.data(), buf.size(), 0);
    if (n < 0) return std::nullopt;
    buf.resize(static_cast<std::size_t>(n));
    return buf;
  }

 private:
  int fd_ = -1;
  std::uint16_t port_ = 0;
};

/// A frame whose joints all have random valid local rotations (up to
/// `max_angle` rad), rest offsets as translations (the hips at `hips`),
/// world poses by forward kinematics, and random twists / rates.
inline fusion::Frame random_frame(const skel::Skeleton& s, std::uint32_t seed,
                                  double max_angle = 1.2,
                                  const Eigen::Vector3d& hips = Eigen::Vector3d(0.1, -0.2, 1.0)) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  fusion::Frame f;
  f.t_ns = 1'000'000'000 + static_cast<std::int64_t>(seed) * 10'000'000;
  f.seq = seed;
  std::array<Eigen::Quaterniond, skel::kJointCount> q;
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    Eigen::Vector3d axis(u(rng), u(rng), u(rng));
    if (axis.norm() < 1e-3) axis = Eigen::Vector3d::UnitZ();
    q[j] = Eigen::Quaterniond(Eigen::AngleAxisd(max_angle * u(rng), axis.normalized()));
  }
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    const auto idx = static_cast<skel::JointIndex>(j);
    fusion::JointState& js = f.joints[j];
    const Eigen::Vector3d t =
        s.info(idx).parent == skel::kNoParent ? hips : s.info(idx).rest_offset;
    js.local = dem::from_rotation_translation(q[j], t);
    js.pose = dem::log(js.local);
    for (int k = 0; k < 3; ++k) {
      js.twist.ang[k] = u(rng);
      js.twist.lin[k] = u(rng);
      js.rates.rot[k] = u(rng);
      js.rates.lin[k] = u(rng);
    }
    js.flags.orientation_valid = true;
    js.flags.orientation_tracked = true;
    js.flags.angular_velocity_valid = true;
    js.flags.linear_velocity_valid = (j % 3) == 0;
    js.flags.limit_active = (j % 5) == 0;
    js.flags.source = static_cast<fusion::PoseSource>(j % 7);
  }
  // World poses from the locals (the hips' "local" is its world pose).
  for (const skel::JointIndex j : s.kinematic_order()) {
    const skel::JointIndex p = s.info(j).parent;
    f.joints[j].world =
        p == skel::kNoParent ? f.joints[j].local : f.joints[p].world * f.joints[j].local;
    f.joints[j].angular_velocity_world = Eigen::Vector3d(u(rng), u(rng), u(rng));
    f.joints[j].velocity_world = Eigen::Vector3d(u(rng), u(rng), u(rng));
  }
  return f;
}

}  // namespace demtrack::daemon::test
