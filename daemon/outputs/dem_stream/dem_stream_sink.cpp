#include "daemon/outputs/dem_stream/dem_stream_sink.hpp"

#include <cmath>

namespace demtrack::daemon {
namespace {

template <std::size_t N>
void copy3(const Eigen::Vector3d& v, std::array<double, N>& a, std::size_t at) {
  a[at] = v.x();
  a[at + 1] = v.y();
  a[at + 2] = v.z();
}

bool finite(const client::JointRecord& r) {
  auto ok = [](const auto& a) {
    for (const double d : a) {
      if (!std::isfinite(d)) return false;
    }
    return true;
  };
  return ok(r.pose) && ok(r.twist) && ok(r.rates) && ok(r.world_rotation) && ok(r.world_position);
}

}  // namespace

std::uint16_t stream_flags(const fusion::JointFlags& f) {
  std::uint16_t bits = 0;
  if (f.orientation_valid) bits |= client::kOrientationValid;
  if (f.orientation_tracked) bits |= client::kOrientationTracked;
  if (f.angular_velocity_valid) bits |= client::kAngularVelocityValid;
  if (f.linear_velocity_valid) bits |= client::kLinearVelocityValid;
  if (f.limit_active) bits |= client::kLimitActive;
  return static_cast<std::uint16_t>(bits | ((static_cast<unsigned>(f.source) & 0xF) << 8));
}

void to_stream_frame(const fusion::Frame& frame, client::Frame& out) {
  out.frame_seq = frame.seq;
  out.t_ns = frame.t_ns;
  out.joints.resize(frame.joints.size());
  for (std::size_t j = 0; j < frame.joints.size(); ++j) {
    const fusion::JointState& s = frame.joints[j];
    client::JointRecord& r = out.joints[j];
    r.index = static_cast<std::uint16_t>(j);
    r.flags = stream_flags(s.flags);
    copy3(s.pose.rot, r.pose, 0);
    copy3(s.pose.lin, r.pose, 3);
    copy3(s.twist.ang, r.twist, 0);
    copy3(s.twist.lin, r.twist, 3);
    copy3(s.rates.rot, r.rates, 0);
    copy3(s.rates.lin, r.rates, 3);
    const Eigen::Quaterniond& q = s.world.real;
    r.world_rotation = {q.x(), q.y(), q.z(), q.w()};
    copy3(dem::translation(s.world), r.world_position, 0);
    if (!finite(r)) {
      // Never a NaN on the wire (the receiver would drop the whole part):
      // the neutral values, flagged invalid with source "invalid".
      r = client::JointRecord{};
      r.index = static_cast<std::uint16_t>(j);
      r.flags = static_cast<std::uint16_t>(static_cast<unsigned>(fusion::PoseSource::invalid) << 8);
    }
  }
}

DemStreamSink::DemStreamSink(std::string name, std::unique_ptr<DatagramSocket> socket,
                             std::size_t max_datagram, double rate_hz)
    : name_(std::move(name)),
      sender_(std::move(socket)),
      max_datagram_(max_datagram),
      rate_(rate_hz) {}

void DemStreamSink::write(const fusion::Frame& frame) {
  if (!rate_.due(frame.t_ns)) return;
  to_stream_frame(frame, scratch_);
  scratch_.stream_seq = stream_seq_++;
  client::encode(scratch_, max_datagram_, bytes_, ends_);
  sender_.send_frame(ends_.size(), [&](std::size_t i) {
    const std::size_t begin = i == 0 ? 0 : ends_[i - 1];
    return std::span<const std::uint8_t>(bytes_.data() + begin, ends_[i] - begin);
  });
}

SinkStats DemStreamSink::stats() const { return sender_.stats(); }

std::unique_ptr<FrameSink> make_dem_stream_sink(const DemStreamOptions& options,
                                                const skel::Skeleton& /*skeleton*/,
                                                std::string& error) {
  if (!options.unix_path.empty()) {
    auto socket = DatagramSocket::unix_path(options.unix_path, error);
    if (!socket) return nullptr;
    return std::make_unique<DemStreamSink>("dem-stream unix:" + options.unix_path,
                                           std::move(socket), 0, options.rate_hz);
  }
  auto socket = DatagramSocket::udp(options.address, options.port, error);
  if (!socket) return nullptr;
  return std::make_unique<DemStreamSink>(
      "dem-stream " + options.address + ":" + std::to_string(options.port), std::move(socket),
      client::kMaxUdpDatagram, options.rate_hz);
}

}  // namespace demtrack::daemon
