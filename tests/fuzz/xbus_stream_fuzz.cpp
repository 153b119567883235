// libFuzzer: arbitrary bytes as a USB bulk stream into the "xbus"
// decoder (split into chunks whose sizes come from the input), as a bare
// MTData2 payload, and as the message stream of both sides of the start
// sequence. Samples must never carry non-finite values; only the device
// sends WakeUp, only the host answers it (WakeUpAck).
#include <cmath>
#include <cstdlib>

#include "devices/xbus/xbus_config.hpp"
#include "devices/xbus/xbus_decoder.hpp"

namespace {

void check(const Eigen::Vector3d* v) {
  if (v != nullptr && !v->allFinite()) std::abort();
}

struct Check final : demtrack::SampleSink {
  void on_imu(const demtrack::ImuSample& s) override {
    check(s.gyro ? &*s.gyro : nullptr);
    check(s.accel ? &*s.accel : nullptr);
    check(s.free_accel ? &*s.free_accel : nullptr);
    check(s.mag ? &*s.mag : nullptr);
    check(s.delta_v ? &*s.delta_v : nullptr);
    if (s.orientation &&
        (!s.orientation->coeffs().allFinite() || std::abs(s.orientation->norm() - 1.0) > 1e-9)) {
      std::abort();
    }
    if (s.delta_q && !s.delta_q->coeffs().allFinite()) std::abort();
  }
  void on_glove(const demtrack::GloveSample&) override {}
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  demtrack::XbusDecoder dec;
  Check sink;
  const std::size_t chunk = 1 + data[0] % 64;
  demtrack::Packet p;
  p.transport = demtrack::Transport::usb;
  p.kind = demtrack::PacketKind::usb_in;
  for (std::size_t off = 1; off < size; off += chunk) {
    p.bytes.assign(data + off, data + std::min(size, off + chunk));
    p.t_ns = static_cast<std::int64_t>(off);
    dec.decode(p, sink);
  }

  demtrack::ImuSample s;
  demtrack::DecodeErrors errors;
  if (demtrack::xbus::decode_mtdata2({data + 1, size - 1}, s, errors)) {
    sink.on_imu(s);
    // Whatever decoded must encode again under a float64 configuration.
    demtrack::xbus::OutputConfiguration all;
    for (const auto t :
         {demtrack::xbus::DataType::quaternion, demtrack::xbus::DataType::rate_of_turn,
          demtrack::xbus::DataType::acceleration, demtrack::xbus::DataType::status_byte,
          demtrack::xbus::DataType::status_word}) {
      all.items.push_back({t, demtrack::xbus::Precision::float64, s.frame, 0});
    }
    std::vector<std::uint8_t> out;
    if (!demtrack::xbus::encode_mtdata2(s, all, out).empty()) std::abort();
  }

  // The device-side responder must answer any message without crashing,
  // and a run of one-byte host messages (Reset, WakeUpAck, ... in any
  // order) must never make it send WakeUpAck.
  namespace mid = demtrack::xbus::mid;
  demtrack::xbus::DeviceResponder responder;
  std::vector<demtrack::xbus::Message> replies;
  responder.on_host_message({0xFF, data[0], {data + 1, data + size}}, replies);
  for (std::size_t i = 1; i < size && i < 64; ++i) {
    if ((data[i] & 0x80) != 0) responder.wakeup_window_elapsed();
    responder.on_host_message({0xFF, static_cast<std::uint8_t>(data[i] & 0x7F), {}}, replies);
  }
  for (const auto& r : replies)
    if (r.mid == mid::kWakeUpAck) std::abort();

  // The host side fed the same bytes as device messages: it answers a
  // WakeUp at most with one WakeUpAck, and never sends WakeUp itself.
  demtrack::xbus::Configurator host({});
  host.start(0);
  int wakeups = 0;
  for (std::size_t i = 1; i < size && i < 64; ++i) {
    wakeups += data[i] == mid::kWakeUp ? 1 : 0;
    host.on_message({0xFF, data[i], {}}, static_cast<std::int64_t>(i));
    host.poll(static_cast<std::int64_t>(i) * 100'000'000);
  }
  int acks = 0;
  for (const auto& m : host.take_outgoing()) {
    if (m.mid == mid::kWakeUp) std::abort();
    acks += m.mid == mid::kWakeUpAck ? 1 : 0;
  }
  if (acks > wakeups) std::abort();
  return 0;
}
