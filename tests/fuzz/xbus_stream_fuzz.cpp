// libFuzzer: arbitrary bytes as a USB bulk stream into the "xbus"
// decoder (split into chunks whose sizes come from the input), and as a
// bare MTData2 payload. Samples must never carry non-finite values.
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
          demtrack::xbus::DataType::acceleration}) {
      all.items.push_back({t, demtrack::xbus::Precision::float64, s.frame, 0});
    }
    std::vector<std::uint8_t> out;
    if (!demtrack::xbus::encode_mtdata2(s, all, out).empty()) std::abort();
  }

  // The device-side responder must answer any message without crashing.
  demtrack::xbus::DeviceResponder responder;
  std::vector<demtrack::xbus::Message> replies;
  responder.on_host_message({0xFF, data[0], {data + 1, data + size}}, replies);
  return 0;
}
