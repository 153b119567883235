#include "demtrack_client.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <system_error>

namespace demtrack::client {

const std::array<const char*, kJointCount> kJointNames = {"hips",
                                                          "spine",
                                                          "chest",
                                                          "left_shoulder",
                                                          "left_upper_arm",
                                                          "left_forearm",
                                                          "right_shoulder",
                                                          "right_upper_arm",
                                                          "right_forearm",
#define DEMTRACK_CLIENT_HAND(side)                                                                 \
  side "palm", side "wrist", side "thumb_metacarpal", side "thumb_proximal", side "thumb_distal",  \
      side "thumb_tip", side "index_metacarpal", side "index_proximal", side "index_intermediate", \
      side "index_distal", side "index_tip", side "middle_metacarpal", side "middle_proximal",     \
      side "middle_intermediate", side "middle_distal", side "middle_tip", side "ring_metacarpal", \
      side "ring_proximal", side "ring_intermediate", side "ring_distal", side "ring_tip",         \
      side "little_metacarpal", side "little_proximal", side "little_intermediate",                \
      side "little_distal", side "little_tip"
                                                          DEMTRACK_CLIENT_HAND("left_"),
                                                          DEMTRACK_CLIENT_HAND("right_")
#undef DEMTRACK_CLIENT_HAND
};

namespace {

// Little-endian field access, independent of the host's byte order.
void put16(std::uint8_t* p, std::uint16_t v) {
  p[0] = static_cast<std::uint8_t>(v);
  p[1] = static_cast<std::uint8_t>(v >> 8);
}
void put64(std::uint8_t* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_double(std::uint8_t* p, double d) {
  std::uint64_t v = 0;
  std::memcpy(&v, &d, 8);
  put64(p, v);
}
std::uint16_t get16(const std::uint8_t* p) {
  return static_cast<std::uint16_t>(p[0] | (p[1] << 8));
}
std::uint64_t get64(const std::uint8_t* p) {
  std::uint64_t v = 0;
  for (int i = 7; i >= 0; --i) v = (v << 8) | p[i];
  return v;
}
double get_double(const std::uint8_t* p) {
  const std::uint64_t v = get64(p);
  double d = 0;
  std::memcpy(&d, &v, 8);
  return d;
}

template <std::size_t N>
void put_doubles(std::uint8_t* p, const std::array<double, N>& a) {
  for (std::size_t i = 0; i < N; ++i) put_double(p + 8 * i, a[i]);
}
template <std::size_t N>
bool get_doubles(const std::uint8_t* p, std::array<double, N>& a) {
  bool finite = true;
  for (std::size_t i = 0; i < N; ++i) {
    a[i] = get_double(p + 8 * i);
    finite = finite && std::isfinite(a[i]);
  }
  return finite;
}

void encode_record(std::uint8_t* p, const JointRecord& r) {
  put16(p, r.index);
  put16(p + 2, r.flags);
  std::memset(p + 4, 0, 4);
  put_doubles(p + 8, r.pose);
  put_doubles(p + 56, r.twist);
  put_doubles(p + 104, r.rates);
  put_doubles(p + 152, r.world_rotation);
  put_doubles(p + 184, r.world_position);
}

bool decode_record(const std::uint8_t* p, JointRecord& r) {
  r.index = get16(p);
  r.flags = get16(p + 2);
  bool finite = get_doubles(p + 8, r.pose);
  finite = get_doubles(p + 56, r.twist) && finite;
  finite = get_doubles(p + 104, r.rates) && finite;
  finite = get_doubles(p + 152, r.world_rotation) && finite;
  finite = get_doubles(p + 184, r.world_position) && finite;
  return finite;
}

}  // namespace

void encode(const Frame& frame, std::size_t max_datagram, std::vector<std::uint8_t>& bytes,
            std::vector<std::size_t>& ends) {
  bytes.clear();
  ends.clear();
  const std::size_t n = frame.joints.size();
  std::size_t per_part = n == 0 ? 1 : n;
  if (max_datagram > kHeaderSize + kRecordSize) {
    per_part = (max_datagram - 1 - kHeaderSize) / kRecordSize;
  }
  const std::size_t parts = n == 0 ? 1 : (n + per_part - 1) / per_part;
  bytes.resize(parts * kHeaderSize + n * kRecordSize);
  std::uint8_t* p = bytes.data();
  for (std::size_t part = 0; part < parts; ++part) {
    const std::size_t first = part * per_part;
    const std::size_t count = first + per_part <= n ? per_part : n - first;
    std::memcpy(p, kMagic, 4);
    put16(p + 4, kVersion);
    put16(p + 6, kHeaderSize);
    put16(p + 8, kRecordSize);
    put16(p + 10, static_cast<std::uint16_t>(n));
    p[12] = static_cast<std::uint8_t>(part);
    p[13] = static_cast<std::uint8_t>(parts);
    put16(p + 14, static_cast<std::uint16_t>(count));
    put64(p + 16, frame.stream_seq);
    put64(p + 24, frame.frame_seq);
    put64(p + 32, static_cast<std::uint64_t>(frame.t_ns));
    put16(p + 40, static_cast<std::uint16_t>(first));
    std::memset(p + 42, 0, 6);
    p += kHeaderSize;
    for (std::size_t i = 0; i < count; ++i, p += kRecordSize) {
      encode_record(p, frame.joints[first + i]);
    }
    ends.push_back(static_cast<std::size_t>(p - bytes.data()));
  }
}

bool Reassembler::reject(std::uint64_t Stats::*counter, const std::string& why) {
  ++(stats_.*counter);
  stats_.last_error = why;
  return false;
}

bool Reassembler::feed(const std::uint8_t* data, std::size_t size) {
  ++stats_.datagrams;
  if (size < 8 || std::memcmp(data, kMagic, 4) != 0) {
    return reject(&Stats::bad_magic, "not a DEM stream datagram (magic)");
  }
  const std::uint16_t version = get16(data + 4);
  if (version != kVersion) {
    return reject(&Stats::bad_version, "unsupported version " + std::to_string(version));
  }
  if (get16(data + 6) != kHeaderSize || size < kHeaderSize) {
    return reject(&Stats::bad_version, "header size " + std::to_string(get16(data + 6)) +
                                           " (datagram " + std::to_string(size) + " bytes)");
  }
  if (get16(data + 8) != kRecordSize) {
    return reject(&Stats::bad_version, "record size " + std::to_string(get16(data + 8)));
  }
  const std::size_t joint_count = get16(data + 10);
  const std::size_t part_index = data[12];
  const std::size_t part_count = data[13];
  const std::size_t records = get16(data + 14);
  const std::uint64_t stream_seq = get64(data + 16);
  const std::size_t first = get16(data + 40);
  if (size != kHeaderSize + records * kRecordSize) {
    return reject(&Stats::bad_length, "datagram of " + std::to_string(size) + " bytes for " +
                                          std::to_string(records) + " records");
  }
  if (part_count == 0 || part_index >= part_count || first + records > joint_count ||
      (records == 0 && joint_count != 0)) {
    return reject(&Stats::bad_length, "part " + std::to_string(part_index) + "/" +
                                          std::to_string(part_count) + " records " +
                                          std::to_string(first) + "+" + std::to_string(records) +
                                          " of " + std::to_string(joint_count));
  }
  std::vector<JointRecord> decoded(records);
  for (std::size_t i = 0; i < records; ++i) {
    if (!decode_record(data + kHeaderSize + i * kRecordSize, decoded[i])) {
      return reject(&Stats::bad_values, "non-finite value in record " + std::to_string(first + i));
    }
  }

  // Which frame does the part belong to?
  if (delivered_any_ && stream_seq <= last_delivered_) {
    // The sender restarted when the sequence starts over well behind;
    // otherwise it is a duplicate or a late part.
    if (stream_seq + 64 < last_delivered_ || (stream_seq == 0 && last_delivered_ > 0)) {
      ++stats_.restarts;
      delivered_any_ = false;
      if (in_progress_) ++stats_.incomplete_frames;
      in_progress_ = false;
    } else {
      return reject(&Stats::stale, "part of frame " + std::to_string(stream_seq) + " after frame " +
                                       std::to_string(last_delivered_));
    }
  }
  if (in_progress_ && stream_seq < partial_.stream_seq) {
    return reject(&Stats::stale, "part of frame " + std::to_string(stream_seq) +
                                     " while assembling " + std::to_string(partial_.stream_seq));
  }
  if (in_progress_ && stream_seq == partial_.stream_seq &&
      (part_count != part_count_ || joint_count != partial_.joints.size())) {
    return reject(&Stats::bad_length,
                  "part disagrees with the other parts of frame " + std::to_string(stream_seq));
  }
  if (!in_progress_ || stream_seq > partial_.stream_seq) {
    if (in_progress_) ++stats_.incomplete_frames;
    in_progress_ = true;
    partial_.stream_seq = stream_seq;
    partial_.frame_seq = get64(data + 24);
    partial_.t_ns = static_cast<std::int64_t>(get64(data + 32));
    partial_.joints.assign(joint_count, JointRecord{});
    have_.assign(part_count, false);
    part_count_ = part_count;
    parts_seen_ = 0;
  }
  if (have_[part_index]) {
    return reject(&Stats::stale, "duplicate part " + std::to_string(part_index) + " of frame " +
                                     std::to_string(stream_seq));
  }
  have_[part_index] = true;
  ++parts_seen_;
  for (std::size_t i = 0; i < records; ++i) partial_.joints[first + i] = decoded[i];
  if (parts_seen_ < part_count_) return false;

  in_progress_ = false;
  if (delivered_any_) stats_.lost_frames += stream_seq - last_delivered_ - 1;
  delivered_any_ = true;
  last_delivered_ = stream_seq;
  ++stats_.frames;
  std::swap(done_, partial_);
  return true;
}

std::unique_ptr<Receiver> Receiver::udp(const std::string& address, std::uint16_t port,
                                        std::string& error) {
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  if (::inet_pton(AF_INET, address.c_str(), &a.sin_addr) != 1) {
    error = "bad IPv4 address '" + address + "'";
    return nullptr;
  }
  std::unique_ptr<Receiver> r(new Receiver);
  r->fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (r->fd_ < 0 || ::bind(r->fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) {
    error = "bind " + address + ":" + std::to_string(port) + ": " +
            std::generic_category().message(errno);
    return nullptr;
  }
  socklen_t len = sizeof(a);
  ::getsockname(r->fd_, reinterpret_cast<sockaddr*>(&a), &len);
  r->port_ = ntohs(a.sin_port);
  // A frame is a burst of ~11 parts; room for many frames of bursts.
  int buffer = 1 << 20;
  ::setsockopt(r->fd_, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof(buffer));
  return r;
}

std::unique_ptr<Receiver> Receiver::unix_path(const std::string& path, std::string& error) {
  sockaddr_un a{};
  if (path.empty() || path.size() >= sizeof(a.sun_path)) {
    error = "bad Unix socket path '" + path + "'";
    return nullptr;
  }
  a.sun_family = AF_UNIX;
  std::memcpy(a.sun_path, path.data(), path.size());
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0 && S_ISSOCK(st.st_mode)) ::unlink(path.c_str());
  std::unique_ptr<Receiver> r(new Receiver);
  r->fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (r->fd_ < 0 || ::bind(r->fd_, reinterpret_cast<sockaddr*>(&a), sizeof(a)) != 0) {
    error = "bind " + path + ": " + std::generic_category().message(errno);
    return nullptr;
  }
  r->unix_path_ = path;
  int buffer = 1 << 20;
  ::setsockopt(r->fd_, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof(buffer));
  return r;
}

Receiver::~Receiver() {
  if (fd_ >= 0) ::close(fd_);
  if (!unix_path_.empty()) ::unlink(unix_path_.c_str());
}

bool Receiver::next(Frame& out, int timeout_ms) {
  buffer_.resize(65536);
  for (;;) {
    pollfd p{fd_, POLLIN, 0};
    const int ready = ::poll(&p, 1, timeout_ms);
    if (ready <= 0) return false;  // timeout (or EINTR: the caller loops)
    const ssize_t n = ::recv(fd_, buffer_.data(), buffer_.size(), MSG_DONTWAIT);
    if (n < 0) continue;
    if (reassembler_.feed(buffer_.data(), static_cast<std::size_t>(n))) {
      out = reassembler_.frame();
      return true;
    }
  }
}

}  // namespace demtrack::client
