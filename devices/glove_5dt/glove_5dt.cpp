#include "devices/glove_5dt/glove_5dt.hpp"

#include <cmath>

#include "devices/hid_text.hpp"

namespace demtrack {

namespace {

constexpr std::array<Glove5dtChannel, 14> kChannels14 = {{
    {0, GloveSensor::thumb_near},
    {1, GloveSensor::thumb_far},
    {2, GloveSensor::thumb_index},
    {3, GloveSensor::index_near},
    {4, GloveSensor::index_far},
    {5, GloveSensor::index_middle},
    {6, GloveSensor::middle_near},
    {7, GloveSensor::middle_far},
    {8, GloveSensor::middle_ring},
    {9, GloveSensor::ring_near},
    {10, GloveSensor::ring_far},
    {11, GloveSensor::ring_little},
    {12, GloveSensor::little_near},
    {13, GloveSensor::little_far},
}};
constexpr std::array<Glove5dtChannel, 5> kChannels5 = {{
    {0, GloveSensor::thumb_near},
    {3, GloveSensor::index_near},
    {6, GloveSensor::middle_near},
    {9, GloveSensor::ring_near},
    {12, GloveSensor::little_near},
}};

constexpr std::uint16_t kLeftBit = 0x0001;
constexpr std::uint16_t kFiveSensorBit = 0x0010;
constexpr std::uint16_t kLinkMask = 0x0006;
constexpr std::uint16_t kPortA = 0x0002;
constexpr std::uint16_t kPortB = 0x0006;

}  // namespace

std::optional<Glove5dtModel> glove_5dt_model(std::uint16_t pid) {
  if ((pid & ~(kLeftBit | kFiveSensorBit | kLinkMask)) != 0) return std::nullopt;
  Glove5dtModel m;
  m.hand = (pid & kLeftBit) != 0 ? Hand::left : Hand::right;
  m.sensors = (pid & kFiveSensorBit) != 0 ? 5 : 14;
  // Port B's pattern contains port A's bit, so it must be tested first.
  const std::uint16_t link = pid & kLinkMask;
  if (link == kPortB) {
    m.link = Glove5dtLink::wireless_b;
  } else if (link == kPortA) {
    m.link = Glove5dtLink::wireless_a;
  } else if (link == 0) {
    m.link = Glove5dtLink::wired;
  } else {
    return std::nullopt;  // 0x0004 alone names no link
  }
  return m;
}

std::uint16_t glove_5dt_pid(const Glove5dtModel& m) {
  std::uint16_t pid = 0;
  if (m.hand == Hand::left) pid |= kLeftBit;
  if (m.sensors == 5) pid |= kFiveSensorBit;
  if (m.link == Glove5dtLink::wireless_a) pid |= kPortA;
  if (m.link == Glove5dtLink::wireless_b) pid |= kPortB;
  return pid;
}

std::span<const Glove5dtChannel> glove_5dt_channels(std::uint8_t sensors) {
  if (sensors == 5) return kChannels5;
  return kChannels14;
}

std::array<std::uint8_t, k5dtReportBytes> encode_5dt_report(const Glove5dtModel& model,
                                                            const GloveSample& sample) {
  std::array<std::uint8_t, k5dtReportBytes> out{};
  for (const Glove5dtChannel& c : glove_5dt_channels(model.sensors)) {
    if (!sample.has(c.sensor)) continue;
    const double v = sample.raw[static_cast<std::size_t>(c.sensor)];
    double r = std::isfinite(v) ? std::nearbyint(v) : 0.0;
    r = r < -32768.0 ? -32768.0 : (r > 32767.0 ? 32767.0 : r);
    const auto u = static_cast<std::uint16_t>(static_cast<std::int16_t>(r));
    out[2U * c.slot] = static_cast<std::uint8_t>(u >> 8);
    out[2U * c.slot + 1U] = static_cast<std::uint8_t>(u & 0xFFU);
  }
  return out;
}

void Glove5dtDecoder::decode(const Packet& packet, SampleSink& sink) {
  using hid::text::cat;
  if (packet.kind != PacketKind::hid_input) {
    errors_.count(DecodeError::unsupported, "5dt-ultra decodes HID input reports only");
    return;
  }
  const auto& b = packet.bytes;
  if (b.size() < k5dtReportBytes) {
    errors_.count(DecodeError::too_short, cat("5DT report of ", b.size(), " bytes, expected 64"));
    return;
  }
  if (b.size() > k5dtReportBytes) {
    errors_.count(DecodeError::too_long, cat("5DT report of ", b.size(), " bytes, expected 64"));
    return;
  }
  GloveSample& s = scratch_;
  s.present.reset();
  s.raw.fill(0.0);
  s.normalized.fill(0.0);
  for (const Glove5dtChannel& c : glove_5dt_channels(model_.sensors)) {
    const auto raw = static_cast<std::int16_t>(
        static_cast<std::uint16_t>((b[2U * c.slot] << 8) | b[2U * c.slot + 1U]));
    if (!accept_any_int16_ && (raw < 0 || raw > 4095)) {
      errors_.count(DecodeError::out_of_range,
                    cat("5DT ", to_string(c.sensor), " (slot ", int{c.slot}, ") = ", int{raw},
                        ", expected 0..4095"));
      return;
    }
    s.set(c.sensor, static_cast<double>(raw), static_cast<double>(raw) * k5dtScale);
  }
  s.device_id = packet.device_id;
  s.host_ns = packet.t_ns;
  s.device_ns.reset();
  s.counter.reset();
  s.hand = model_.hand;
  sink.on_glove(s);
}

}  // namespace demtrack
