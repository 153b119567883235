// Fuzzes the 5DT Data Glove Ultra decoder: byte 0 picks the PID (and the
// permissive int16 mode with bit 7), the rest is the report. Checks: only
// 64-byte reports decode, values are finite and in range, and a decoded
// report re-encodes to the same bytes in every sensor slot.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "devices/glove_5dt/glove_5dt.hpp"

namespace {

using namespace demtrack;

void check(bool ok) {
  if (!ok) std::abort();
}

struct Sink final : SampleSink {
  std::vector<GloveSample> glove;
  void on_imu(const ImuSample&) override { std::abort(); }
  void on_glove(const GloveSample& s) override { glove.push_back(s); }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  const auto model = glove_5dt_model(static_cast<std::uint16_t>(data[0] & 0x17));
  if (!model) return 0;
  const bool loose = (data[0] & 0x80) != 0;
  Glove5dtDecoder dec(*model, loose);
  Packet p;
  p.device_id = "fuzz";
  p.bytes.assign(data + 1, data + size);
  Sink sink;
  dec.decode(p, sink);
  check(sink.glove.size() + dec.errors().total() == 1);
  if (sink.glove.empty()) return 0;
  check(p.bytes.size() == k5dtReportBytes);
  const GloveSample& s = sink.glove[0];
  check(s.present.count() == model->sensors);
  for (std::size_t i = 0; i < kGloveSensorCount; ++i) {
    check(std::isfinite(s.raw[i]) && std::isfinite(s.normalized[i]));
    if (!loose) check(s.normalized[i] >= 0.0 && s.normalized[i] < 1.0);
  }
  const auto bytes = encode_5dt_report(*model, s);
  for (const Glove5dtChannel& c : glove_5dt_channels(model->sensors)) {
    check(bytes[2U * c.slot] == p.bytes[2U * c.slot] &&
          bytes[2U * c.slot + 1U] == p.bytes[2U * c.slot + 1U]);
  }
  return 0;
}
