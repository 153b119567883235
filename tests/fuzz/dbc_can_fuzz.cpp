// libFuzzer: arbitrary CAN frames (4-byte id, then data) into the generic
// DBC codec and the "mti-can" decoder over the shipped MTi-680 DBC plus a
// multiplexed/float test message.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "devices/dbc/dbc_parser.hpp"
#include "devices/dbc/mti_can_decoder.hpp"
#include "tests/source_root.hpp"

namespace {

constexpr const char* kExtra = R"(
BO_ 1792 Mux: 8 X
 SG_ Sel M : 0|8@1+ (1,0) [0|0] "" Y
 SG_ A m1 : 8|32@1- (1,0) [0|0] "" Y
 SG_ B m2 : 15|16@0- (0.5,-3) [0|0] "" Y
 SG_ Inner m3M : 8|8@1+ (1,0) [0|0] "" Y
 SG_ Leaf m5 : 16|48@1+ (1,0) [0|0] "" Y
BO_ 2147485696 Dbl: 8 X
 SG_ D : 0|64@1- (1,0) [0|0] "" Y
SIG_VALTYPE_ 1792 A : 1;
SIG_VALTYPE_ 2147485696 D : 2;
SG_MUL_VAL_ 1792 Leaf Inner 5-9;
)";

struct Check final : demtrack::SampleSink {
  void on_imu(const demtrack::ImuSample& s) override {
    if (s.gyro && !s.gyro->allFinite()) std::abort();
    if (s.delta_v && !s.delta_v->allFinite()) std::abort();
    if (s.orientation && std::abs(s.orientation->norm() - 1.0) > 1e-9) std::abort();
  }
  void on_glove(const demtrack::GloveSample&) override {}
};

std::shared_ptr<const demtrack::dbc::Database> load() {
  const auto path =
      std::filesystem::path(demtrack::test::source_root()) / "devices/dbc/xsens_mti680.dbc";
  std::ifstream in(path);
  std::ostringstream ss;
  ss << in.rdbuf() << kExtra;
  auto r = demtrack::dbc::parse(ss.str());
  if (!r.database) std::abort();
  return std::make_shared<const demtrack::dbc::Database>(std::move(*r.database));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const auto db = load();
  static const auto layout = [] {
    std::string why;
    auto l = demtrack::MtiCanLayout::bind(db, why);
    if (!l) std::abort();
    return *l;
  }();
  demtrack::MtiCanDecoder decoder(
      layout, {{demtrack::MtiCanMessage::sample_time, demtrack::MtiCanMessage::quaternion}});
  Check sink;
  std::size_t off = 0;
  // Several frames per input: [id u32 LE][len u8][data...]
  while (size - off >= 5) {
    std::uint32_t id = 0;
    for (int i = 0; i < 4; ++i)
      id |= std::uint32_t{data[off + static_cast<std::size_t>(i)]} << (8 * i);
    const std::size_t len = std::min<std::size_t>(data[off + 4] % 65, size - off - 5);
    off += 5;
    demtrack::Packet p;
    p.transport = demtrack::Transport::can;
    p.kind = len > 8 ? demtrack::PacketKind::can_fd : demtrack::PacketKind::can;
    p.can_id = id;
    p.bytes.assign(data + off, data + off + len);
    off += len;
    decoder.decode(p, sink);
    std::vector<demtrack::dbc::SignalValue> values;
    demtrack::DecodeErrors errors;
    if (layout.codec().decode(id, p.bytes, values, errors)) {
      for (const auto& v : values) {
        if (!std::isfinite(v.value)) std::abort();
      }
    }
  }
  decoder.flush(sink);
  return 0;
}
