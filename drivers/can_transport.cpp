#include "drivers/can_transport.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

namespace demtrack::drivers {
namespace {

constexpr std::int64_t kNsPerSec = 1'000'000'000;

std::int64_t realtime_ns() {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerSec + ts.tv_nsec;
}

// The CAN FD payload lengths a DLC can express.
bool valid_fd_length(std::size_t n) {
  return n <= 8 || n == 12 || n == 16 || n == 20 || n == 24 || n == 32 || n == 48 || n == 64;
}

// Interface flags via SIOCGIFFLAGS on any socket; -1 when the interface
// does not exist (or the query failed).
int interface_flags(const std::string& ifname) {
  const int s = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (s < 0) return -1;
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, ifname.c_str(), IFNAMSIZ - 1);
  const int rc = ::ioctl(s, SIOCGIFFLAGS, &ifr);
  ::close(s);
  return rc < 0 ? -1 : ifr.ifr_flags;
}

TransportError err(ErrorKind k, int e, std::string msg) {
  return TransportError{k, e, std::move(msg)};
}

}  // namespace

CanErrorInfo decode_can_error(std::uint32_t can_id, const std::uint8_t* data, std::size_t len) {
  CanErrorInfo info;
  info.classes = can_id & CAN_ERR_MASK;
  const std::uint8_t ctrl = (len > 1 && data) ? data[1] : 0;
  std::string text;
  auto add = [&](const char* t) {
    if (!text.empty()) text += ", ";
    text += t;
  };
  if (info.classes & CAN_ERR_TX_TIMEOUT) add("tx timeout");
  if (info.classes & CAN_ERR_LOSTARB) add("lost arbitration");
  if (info.classes & CAN_ERR_PROT) add("protocol violation");
  if (info.classes & CAN_ERR_TRX) add("transceiver error");
  if (info.classes & CAN_ERR_ACK) add("no ack");
  if (info.classes & CAN_ERR_BUSERROR) add("bus error");
  if (info.classes & CAN_ERR_CRTL) {
    if (ctrl & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) {
      info.overflow = true;
      add("controller buffer overflow");
    }
    if (ctrl & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) {
      info.state = CanBusState::warning;
      info.has_state = true;
    }
    if (ctrl & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) {
      info.state = CanBusState::passive;
      info.has_state = true;
    }
    if (ctrl & CAN_ERR_CRTL_ACTIVE) {
      info.state = CanBusState::active;
      info.has_state = true;
    }
  }
  if (info.classes & CAN_ERR_BUSOFF) {
    info.state = CanBusState::bus_off;
    info.has_state = true;
  }
  if (info.classes & CAN_ERR_RESTARTED) {
    info.restarted = true;
    info.state = CanBusState::active;
    info.has_state = true;
    add("controller restarted");
  }
  if (info.has_state)
    add(info.state == CanBusState::passive   ? "error passive"
        : info.state == CanBusState::warning ? "error warning"
        : info.state == CanBusState::bus_off ? "bus-off"
                                             : "error active");
  info.text = text.empty() ? "error frame" : text;
  return info;
}

DeviceBackend::OpenResult CanChannel::open_interface(const std::string& ifname,
                                                     const CanOptions& opts) {
  DeviceBackend::OpenResult r;
  if (ifname.empty() || ifname.size() >= IFNAMSIZ) {
    r.error =
        err(ErrorKind::invalid_argument, EINVAL, "CAN interface name '" + ifname + "' is invalid");
    return r;
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int e = errno;
    if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT) {
      r.error = err(ErrorKind::unsupported, e,
                    "this kernel has no SocketCAN raw sockets (" +
                        std::string(std::generic_category().message(e)) +
                        "); load the modules: modprobe can can_raw");
    } else {
      r.error = error_from_errno(e, "socket(PF_CAN, SOCK_RAW, CAN_RAW)");
    }
    return r;
  }
  auto fail = [&](TransportError e) {
    ::close(fd);
    r.error = std::move(e);
    return std::move(r);
  };
  const unsigned index = if_nametoindex(ifname.c_str());
  if (index == 0) {
    return fail(err(ErrorKind::missing, ENODEV,
                    "CAN interface '" + ifname +
                        "' not found (check 'ip link show'; is the adapter plugged in and its "
                        "driver loaded? for tests: ip link add dev vcan0 type vcan)"));
  }
  ifreq ifr{};
  std::strncpy(ifr.ifr_name, ifname.c_str(), IFNAMSIZ - 1);
  if (::ioctl(fd, SIOCGIFFLAGS, &ifr) == 0 && !(ifr.ifr_flags & IFF_UP)) {
    return fail(err(ErrorKind::missing, ENETDOWN,
                    "CAN interface '" + ifname + "' is down (ip link set " + ifname +
                        " up type can bitrate <bps>)"));
  }
  bool fd_mode = false;
  if (opts.want_fd) {
    ifreq mtu{};
    std::strncpy(mtu.ifr_name, ifname.c_str(), IFNAMSIZ - 1);
    const bool fd_capable = ::ioctl(fd, SIOCGIFMTU, &mtu) == 0 && mtu.ifr_mtu == CANFD_MTU;
    if (fd_capable) {
      const int on = 1;
      fd_mode = ::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FD_FRAMES, &on, sizeof on) == 0;
    }
    if (!fd_mode && opts.require_fd) {
      return fail(
          err(ErrorKind::unsupported, EOPNOTSUPP,
              "CAN interface '" + ifname +
                  "' does not support CAN FD (MTU is not 72); enable it with 'ip link set " +
                  ifname + " type can bitrate <bps> dbitrate <bps> fd on'"));
    }
  }
  if (!opts.filters.empty()) {
    std::vector<can_filter> f(opts.filters.size());
    for (std::size_t i = 0; i < f.size(); ++i) {
      f[i].can_id = opts.filters[i].id;
      f[i].can_mask = opts.filters[i].mask;
    }
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, f.data(),
                     static_cast<socklen_t>(f.size() * sizeof(can_filter))) != 0) {
      return fail(error_from_errno(errno, "CAN_RAW_FILTER on " + ifname));
    }
  }
  if (opts.error_frames) {
    const can_err_mask_t mask = CAN_ERR_MASK;
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask) != 0)
      return fail(error_from_errno(errno, "CAN_RAW_ERR_FILTER on " + ifname));
  }
  if (opts.receive_own) {
    const int on = 1;
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_RECV_OWN_MSGS, &on, sizeof on) != 0)
      return fail(error_from_errno(errno, "CAN_RAW_RECV_OWN_MSGS on " + ifname));
  }
  const int on = 1;
  // Without the kernel timestamp the reader falls back to user-space
  // stamping (counted), so a failure here is not fatal.
  (void)::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMPNS, &on, sizeof on);
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = static_cast<int>(index);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0)
    return fail(error_from_errno(errno, "bind CAN socket to " + ifname));

  DeviceInfo info;
  info.transport = Transport::can;
  info.path = ifname;
  make_device_id(info);
  auto ch = std::make_unique<CanChannel>(fd, std::move(info), fd_mode);
  ch->adopted_ = false;
  r.channel = std::move(ch);
  return r;
}

CanChannel::CanChannel(int fd, DeviceInfo info, bool fd_mode)
    : fd_(fd), info_(std::move(info)), fd_mode_(fd_mode), adopted_(true) {
  info_.transport = Transport::can;
  if (info_.id.empty()) make_device_id(info_);
}

CanChannel::~CanChannel() {
  if (fd_ >= 0) ::close(fd_);
}

bool CanChannel::present() const {
  if (adopted_) return fcntl(fd_, F_GETFD) != -1;
  const int flags = interface_flags(info_.path);
  return flags >= 0 && (flags & IFF_UP);
}

ReadResult CanChannel::read(std::chrono::nanoseconds timeout) {
  ReadResult r;
  // One byte more than the largest frame, to tell an oversized datagram
  // from an exact CAN FD frame even without MSG_TRUNC.
  alignas(canfd_frame) std::array<std::uint8_t, sizeof(canfd_frame) + 8> buf{};
  alignas(cmsghdr) std::array<char, CMSG_SPACE(sizeof(timespec)) + 64> control{};
  iovec iov{buf.data(), buf.size()};
  msghdr msg{};
  auto receive = [&] {
    msg = msghdr{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control.data();
    msg.msg_controllen = control.size();
    return ::recvmsg(fd_, &msg, MSG_DONTWAIT);
  };
  // While streaming a frame is usually already queued: try it first and
  // only poll when there is none (one syscall per frame instead of two).
  ssize_t n = receive();
  if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
    pollfd p{fd_, POLLIN, 0};
    const auto ns = std::max<std::int64_t>(timeout.count(), 0);
    timespec ts{static_cast<time_t>(ns / kNsPerSec), static_cast<long>(ns % kNsPerSec)};
    const int pr = ::ppoll(&p, 1, &ts, nullptr);
    if (pr == 0 || (pr < 0 && errno == EINTR)) return r;  // timeout
    if (pr < 0 || (p.revents & POLLNVAL)) {
      r.status = ReadStatus::gone;
      r.error = error_from_errno(pr < 0 ? errno : EBADF, "poll on " + info_.id);
      return r;
    }
    n = receive();
  }
  const std::int64_t mono_now = monotonic_ns();
  if (n < 0) {
    const int e = errno;
    if (e == EAGAIN || e == EWOULDBLOCK || e == EINTR) return r;
    r.status = ReadStatus::gone;
    r.error = e == ENETDOWN
                  ? err(ErrorKind::missing, e, "CAN interface '" + info_.path + "' went down")
                  : error_from_errno(e, "recvmsg on " + info_.id);
    return r;
  }
  if (n == 0) {
    // A zero-length read is either an empty datagram (garbage, below) or
    // the peer's end of stream on an adopted SOCK_SEQPACKET fd.
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 0) >= 0 && (p.revents & (POLLHUP | POLLRDHUP))) {
      r.status = ReadStatus::gone;
      r.error = err(ErrorKind::missing, 0, info_.id + ": peer closed the CAN socket");
      return r;
    }
  }
  const auto size = static_cast<std::size_t>(n);
  auto bad = [&](ErrorKind k, std::string what) {
    r.status = ReadStatus::error;
    r.error = err(k, 0, info_.id + ": " + what + " (" + std::to_string(size) + "-byte datagram)");
    return r;
  };
  if ((msg.msg_flags & MSG_TRUNC) || size > sizeof(canfd_frame))
    return bad(ErrorKind::oversized, "oversized CAN frame");
  if (size < CAN_MTU) return bad(ErrorKind::short_read, "truncated CAN frame");
  if (size != CAN_MTU && size != CANFD_MTU)
    return bad(ErrorKind::garbage, "not a can_frame or canfd_frame");
  if (size == CANFD_MTU && !fd_mode_)
    return bad(ErrorKind::garbage, "CAN FD frame on a classic channel");

  canfd_frame f{};
  std::memcpy(&f, buf.data(), size);
  const std::size_t len = f.len;
  if (size == CAN_MTU && len > CAN_MAX_DLEN)
    return bad(ErrorKind::garbage, "classic CAN length " + std::to_string(len) + " > 8");
  if (size == CANFD_MTU && (len > CANFD_MAX_DLEN || !valid_fd_length(len)))
    return bad(ErrorKind::garbage,
               "CAN FD length " + std::to_string(len) + " is not a valid DLC length");

  // Kernel receive time: SO_TIMESTAMPNS is CLOCK_REALTIME; the pipeline runs
  // on CLOCK_MONOTONIC, so shift by the clocks' current offset.
  bool have_ts = false;
  std::int64_t t_ns = mono_now;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS &&
        c->cmsg_len >= CMSG_LEN(sizeof(timespec))) {
      timespec kts{};
      std::memcpy(&kts, CMSG_DATA(c), sizeof kts);
      const std::int64_t real = static_cast<std::int64_t>(kts.tv_sec) * kNsPerSec + kts.tv_nsec;
      const std::int64_t offset = realtime_ns() - monotonic_ns();
      t_ns = std::min(real - offset, mono_now);  // a clock step must not stamp the future
      have_ts = true;
    }
  }
  if (have_ts) {
    ++kernel_ts_;
  } else {
    ++fallback_ts_;
    r.timestamp_fallback = true;
  }

  r.status = ReadStatus::packet;
  Packet& pk = r.packet;
  pk.transport = Transport::can;
  pk.t_ns = t_ns;
  pk.can_id = f.can_id;
  pk.bytes.assign(f.data, f.data + len);
  if (f.can_id & CAN_ERR_FLAG) {
    pk.kind = PacketKind::can_error;
    const CanErrorInfo ei = decode_can_error(f.can_id, f.data, len);
    const ErrorKind kind = ei.overflow ? ErrorKind::overflow : ErrorKind::bus_error;
    r.error = err(kind, 0, info_.id + ": " + ei.text);
    const CanBusState before = bus_state_.load(std::memory_order_relaxed);
    if (ei.has_state) bus_state_.store(ei.state, std::memory_order_relaxed);
    if ((ei.has_state && ei.state != before) || ei.restarted || ei.overflow)
      r.status_change = "CAN " + info_.path + ": " + ei.text;
  } else {
    pk.kind = size == CANFD_MTU ? PacketKind::can_fd : PacketKind::can;
    pk.can_flags = size == CANFD_MTU ? f.flags : 0;
  }
  return r;
}

WriteResult CanChannel::write(const OutMessage& m) {
  WriteResult r;
  if (m.request != Request::can_frame) {
    r.error =
        err(ErrorKind::invalid_argument, EINVAL, info_.id + ": CAN channels only write CAN frames");
    return r;
  }
  if (m.can_fd && !fd_mode_) {
    r.error = err(ErrorKind::unsupported, EOPNOTSUPP,
                  info_.id + ": CAN FD frame on a channel without CAN FD");
    return r;
  }
  const std::size_t max = m.can_fd ? CANFD_MAX_DLEN : CAN_MAX_DLEN;
  if (m.data.size() > max || (m.can_fd && !valid_fd_length(m.data.size()))) {
    r.error = err(ErrorKind::invalid_argument, EINVAL,
                  info_.id + ": " + std::to_string(m.data.size()) + " data bytes do not fit a " +
                      (m.can_fd ? "CAN FD" : "classic CAN") + " frame");
    return r;
  }
  canfd_frame f{};
  f.can_id = m.can_id;
  f.len = static_cast<std::uint8_t>(m.data.size());
  if (m.can_fd) f.flags = m.can_flags;
  if (!m.data.empty()) std::memcpy(f.data, m.data.data(), m.data.size());
  const std::size_t size = m.can_fd ? CANFD_MTU : CAN_MTU;
  const ssize_t n = ::write(fd_, &f, size);
  if (n < 0) {
    r.error = error_from_errno(errno, "write CAN frame on " + info_.id);
    return r;
  }
  if (static_cast<std::size_t>(n) != size) {
    r.error = err(ErrorKind::io, 0, info_.id + ": short CAN write");
    return r;
  }
  r.transferred = m.data.size();
  return r;
}

std::vector<DeviceInfo> CanBackend::enumerate() {
  std::vector<DeviceInfo> out;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator("/sys/class/net", ec)) {
    std::ifstream type(entry.path() / "type");
    int t = 0;
    // ARPHRD_CAN = 280: CAN, CAN FD and vcan interfaces alike.
    if (!(type >> t) || t != 280) continue;
    DeviceInfo d;
    d.transport = Transport::can;
    d.path = entry.path().filename().string();
    make_device_id(d);
    out.push_back(std::move(d));
  }
  return out;
}

DeviceBackend::OpenResult CanBackend::open(const DeviceInfo& device) {
  return CanChannel::open_interface(device.path, opts_);
}

}  // namespace demtrack::drivers
