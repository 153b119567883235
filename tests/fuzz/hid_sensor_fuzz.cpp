// Fuzzes the HID Sensor decoder with input and feature reports against the
// simulator's sensor-hub descriptor (byte 0 picks which sensors it has and
// the packet kind), or against a descriptor taken from the input itself
// (byte 0 bit 7; byte 1 = descriptor length). Checks: no non-finite value
// leaves the decoder, a decoded sample re-encodes to a report that decodes
// without error, and errors are counted, never thrown.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <vector>

#include "devices/hid/hid_sensor.hpp"
#include "devices/hid/hid_sensor_hub.hpp"

namespace {

using namespace demtrack;

void check(bool ok) {
  if (!ok) std::abort();
}

bool finite(const std::optional<Eigen::Vector3d>& v) { return !v || v->allFinite(); }

struct Sink final : SampleSink {
  std::vector<ImuSample> imu;
  void on_imu(const ImuSample& s) override { imu.push_back(s); }
  void on_glove(const GloveSample&) override { std::abort(); }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const std::uint8_t mode = data[0];
  std::span<const std::uint8_t> rest(data + 1, size - 1);
  std::vector<std::uint8_t> descriptor;
  if ((mode & 0x80) != 0) {
    if (rest.empty()) return 0;
    const std::size_t n = std::min<std::size_t>(rest[0], rest.size() - 1);
    descriptor.assign(rest.begin() + 1, rest.begin() + 1 + static_cast<std::ptrdiff_t>(n));
    rest = rest.subspan(1 + n);
  } else {
    hid::SensorHubOptions o;
    o.accelerometer = (mode & 0x01) == 0;
    o.gyrometer = (mode & 0x02) == 0;
    o.compass = (mode & 0x04) == 0;
    o.orientation = (mode & 0x08) == 0;
    descriptor = hid::sensor_hub_descriptor(o);
  }
  hid::LayoutResult layout = hid::HidSensorLayout::from_descriptor(descriptor);
  if (!layout.layout) return 0;
  hid::HidSensorDecoder dec(std::move(*layout.layout));
  Packet p;
  p.device_id = "fuzz";
  p.kind = (mode & 0x40) != 0 ? PacketKind::hid_feature : PacketKind::hid_input;
  p.bytes.assign(rest.begin(), rest.end());
  Sink sink;
  dec.decode(p, sink);
  check(sink.imu.size() <= 1);
  for (const ImuSample& s : sink.imu) {
    check(finite(s.accel) && finite(s.gyro) && finite(s.mag));
    if (s.orientation)
      check(s.orientation->coeffs().allFinite() && std::abs(s.orientation->norm() - 1.0) < 1e-9);
    // Re-encode and decode again: must be accepted.
    const std::uint8_t id = dec.layout().numbered() ? p.bytes[0] : 0;
    hid::CodecError e;
    auto again = dec.layout().encode_input(id, s, e);
    if (!again) {
      // The one legitimate refusal: a rotation too fine for a coarse field.
      check(e.kind == DecodeError::out_of_range && s.orientation.has_value());
      break;
    }
    const std::uint64_t before = dec.errors().total();
    p.bytes = *again;
    dec.decode(p, sink);
    check(dec.errors().total() == before);
    break;
  }
  return 0;
}
