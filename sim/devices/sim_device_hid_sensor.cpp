#include "sim/devices/sim_device_hid_sensor.hpp"

#include <stdexcept>

namespace demtrack::sim {
namespace {

hid::HidSensorLayout parse(const std::vector<std::uint8_t>& descriptor) {
  auto r = hid::HidSensorLayout::from_descriptor(descriptor);
  if (!r.layout) {
    throw std::invalid_argument("simulated HID sensor hub: descriptor rejected: " +
                                r.error.message);
  }
  return std::move(*r.layout);
}

// The device clock as the report's timestamp field counts it: wrapped at
// the field's range (counts of ns_multiplier ns, or 1/ns_divisor ns).
std::int64_t wrapped_ns(std::int64_t device_ns, const hid::TimestampChannel& ts) {
  const hid::SensorChannel& c = ts.channel;
  if (c.logical_min != 0 || c.logical_max <= 0 || ts.ns_divisor != 1) return device_ns;
  const std::int64_t counts = device_ns / ts.ns_multiplier;
  const std::int64_t span = c.logical_max + 1;
  return (counts % span) * ts.ns_multiplier + device_ns % ts.ns_multiplier;
}

}  // namespace

SimHidSensorDevice::SimHidSensorDevice(hid::SensorHubOptions options)
    : descriptor_(hid::sensor_hub_descriptor(options)), layout_(parse(descriptor_)) {}

std::string SimHidSensorDevice::emit(const ImuSample& sample, double sample_t, SimLink& link,
                                     std::vector<Packet>& out) {
  reports_.clear();
  for (const hid::SensorReport& r : layout_.reports()) {
    if (r.sensor != sample.sensor) continue;
    const bool carries = (r.accel && sample.accel) || (r.gyro && sample.gyro) ||
                         (r.mag && sample.mag) || (r.quat && sample.orientation);
    if (!carries) continue;
    ImuSample s = sample;
    if (r.timestamp && s.device_ns) s.device_ns = wrapped_ns(*s.device_ns, *r.timestamp);
    hid::CodecError e;
    auto bytes = layout_.encode_input(r.report_id, s, e);
    if (!bytes) return "HID sensor report " + std::to_string(r.report_id) + ": " + e.message;
    reports_.push_back(std::move(*bytes));
  }
  double delay = 0;
  for (auto& bytes : reports_) {
    out.push_back(link.make(sample_t, delay, std::move(bytes)));
    delay += 0.1e-3;
  }
  return {};
}

}  // namespace demtrack::sim
