#include "daemon/outputs/dds/station_announcement_message.hpp"

#ifdef DEMTRACK_HAVE_CYCLONEDDS

#include <cmath>

#include "daemon/outputs/dds/ros2_name.hpp"

namespace demtrack::daemon {

namespace {

char* c_str(std::string& s) { return s.data(); }

bool rate_ok(double r) { return std::isfinite(r) && r >= 0 && r < 1e6; }

std::string text(const char* s) { return s == nullptr ? std::string() : std::string(s); }

}  // namespace

StationAnnouncementMessage::StationAnnouncementMessage(const DdsOptions& o,
                                                       const StationAnnouncement& a,
                                                       std::int64_t realtime_ns)
    : options_(o), a_(a), frame_id_(o.station + "/world") {
  sample_.header.stamp.sec = static_cast<std::int32_t>(realtime_ns / 1'000'000'000);
  sample_.header.stamp.nanosec = static_cast<std::uint32_t>(realtime_ns % 1'000'000'000);
  sample_.header.frame_id = c_str(frame_id_);
  sample_.name = c_str(options_.station);
  sample_.user = c_str(a_.user);
  sample_.source = c_str(a_.source);
  sample_.pipeline_state = c_str(a_.pipeline_state);
  sample_.frame_rate_hz = a_.frame_rate_hz;
  sample_.output_rate_hz = o.rate_hz;
  sample_.frames = a_.frames;
  sample_.lease_ms = static_cast<std::uint32_t>(std::lround(o.lease_s * 1000.0));
  for (StationAnnouncement::Device& d : a_.devices) {
    devices_.push_back({c_str(d.slot), c_str(d.state), d.rate_hz});
  }
  for (std::string& s : a_.outputs) outputs_.push_back(c_str(s));
  sample_.devices = {static_cast<std::uint32_t>(devices_.size()),
                     static_cast<std::uint32_t>(devices_.size()), devices_.data(), false};
  sample_.outputs = {static_cast<std::uint32_t>(outputs_.size()),
                     static_cast<std::uint32_t>(outputs_.size()), outputs_.data(), false};
}

std::optional<HeardStation> heard_station(const demtrack_msgs_msg_dds__Station_& m,
                                          std::string& why) {
  HeardStation h;
  h.name = text(m.name);
  if (!is_ros2_name_token(h.name)) {
    why = "station name '" + h.name + "' is not a ROS 2 name token";
    return std::nullopt;
  }
  if (m.lease_ms < 1000 || m.lease_ms > 25000) {
    why = "station " + h.name + ": lease " + std::to_string(m.lease_ms) + " ms outside 1 … 25 s";
    return std::nullopt;
  }
  if (!rate_ok(m.frame_rate_hz) || !rate_ok(m.output_rate_hz)) {
    why = "station " + h.name + ": a rate that is negative or not finite";
    return std::nullopt;
  }
  if (m.header.stamp.nanosec >= 1'000'000'000) {
    why = "station " + h.name + ": stamp nanoseconds out of range";
    return std::nullopt;
  }
  h.lease_ms = m.lease_ms;
  h.output_rate_hz = m.output_rate_hz;
  h.stamp_realtime_ns =
      static_cast<std::int64_t>(m.header.stamp.sec) * 1'000'000'000 + m.header.stamp.nanosec;
  StationAnnouncement& a = h.announcement;
  a.user = text(m.user);
  a.source = text(m.source);
  a.pipeline_state = text(m.pipeline_state);
  a.frame_rate_hz = m.frame_rate_hz;
  a.frames = m.frames;
  for (std::uint32_t i = 0; i < m.devices._length; ++i) {
    const auto& d = m.devices._buffer[i];
    if (!rate_ok(d.rate_hz)) {
      why = "station " + h.name + ": a device rate that is negative or not finite";
      return std::nullopt;
    }
    a.devices.push_back({text(d.slot), text(d.state), d.rate_hz});
  }
  for (std::uint32_t i = 0; i < m.outputs._length; ++i)
    a.outputs.push_back(text(m.outputs._buffer[i]));
  return h;
}

}  // namespace demtrack::daemon

#endif
