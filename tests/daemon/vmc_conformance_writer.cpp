// Writes VMC datagrams (and one message with every OSC argument type) to
// files, each with a JSON manifest of what liblo reads in it, for
// tests/daemon/vmc-osc-conformance/check.mjs to decode with a second
// independent OSC implementation (osc.js) and compare field by field.
// Usage: vmc_conformance_writer <out-dir>
#include <array>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "daemon/outputs/vmc/osc_message.hpp"
#include "daemon/outputs/vmc/vmc_encoder.hpp"
#include "tests/daemon/liblo_osc_reader.hpp"
#include "tests/daemon/osc_every_type.hpp"
#include "tests/daemon/output_test_support.hpp"

namespace {

using namespace demtrack::daemon;

// The manifest is liblo's view of the bytes; osc_liblo_conformance_test
// pins liblo's view to the values our encoder was given.
std::string manifest(const test::LoPacket& p) {
  using Json = nlohmann::ordered_json;
  Json messages = Json::array();
  for (const auto& msg : p.messages) {
    Json args = Json::array();
    for (std::size_t a = 0; a < msg.args.size(); ++a) {
      const char t = msg.type_tags[a];
      const auto& v = msg.args[a];
      Json value;
      if (t == 'i')
        value = std::get<std::int32_t>(v);
      else if (t == 'f')
        value = std::get<float>(v);
      else if (t == 's')
        value = std::get<std::string>(v);
      else if (t == 'h')
        value = std::to_string(std::get<std::int64_t>(v));  // beyond JavaScript's exact integers
      else if (t == 'd')
        value = std::get<double>(v);
      else if (t == 't') {
        const auto tt = std::get<test::LoTimeTag>(v).value;
        value = {tt >> 32, tt & 0xffffffffu};
      } else if (t == 'b')
        value = std::get<std::vector<std::uint8_t>>(v);
      else
        value = std::get<bool>(v);
      args.push_back({{"type", std::string(1, t)}, {"value", std::move(value)}});
    }
    messages.push_back({{"address", msg.address}, {"args", std::move(args)}});
  }
  const Json j = {{"is_bundle", p.is_bundle},
                  {"time_tag_hi", p.time_tag >> 32},
                  {"time_tag_lo", p.time_tag & 0xffffffffu},
                  {"messages", std::move(messages)}};
  return j.dump();
}

bool write(const std::string& dir, const std::string& stem, std::span<const std::uint8_t> bytes) {
  const test::LoReadResult r = test::liblo_read(bytes);
  if (!r.packet) {
    std::fprintf(stderr, "%s: liblo rejects it: %s\n", stem.c_str(), r.error.c_str());
    return false;
  }
  std::ofstream(dir + "/" + stem + ".osc", std::ios::binary)
      .write(reinterpret_cast<const char*>(bytes.data()),
             static_cast<std::streamsize>(bytes.size()));
  std::ofstream(dir + "/" + stem + ".json") << manifest(*r.packet) << "\n";
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <out-dir>\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  const auto skeleton = demtrack::skel::Skeleton::from_measurements({});
  bool ok = true;
  int files = 0;
  for (const auto mode : {VmcOptions::Mode::performer, VmcOptions::Mode::assistant}) {
    vmc::Encoder e(mode, skeleton);
    auto frame = demtrack::daemon::test::random_frame(skeleton, 77);
    frame.joints[20].flags.orientation_valid = false;  // one neutral bone
    e.encode(frame, 12.345, vmc::CalibrationState::calibrated);
    for (std::size_t i = 0; i < e.datagram_count(); ++i) {
      const std::string stem =
          std::string(mode == VmcOptions::Mode::performer ? "performer" : "assistant") + "-" +
          std::to_string(i);
      ok = write(dir, stem, e.datagram(i)) && ok;
      ++files;
    }
  }
  // Every argument type our encoder writes, as a bare message and in a bundle.
  const auto args = test::every_type_args();
  std::vector<std::uint8_t> bytes;
  osc::append_message(bytes, test::kEveryTypeAddress, args);
  ok = write(dir, "all-types", bytes) && ok;
  bytes.clear();
  osc::BundleWriter w(bytes);
  w.begin(test::kEveryTypeBundleTag);
  w.add(test::kEveryTypeAddress, args);
  w.add("/demtrack/empty", {});
  ok = write(dir, "bundle-all-types", bytes) && ok;
  files += 2;
  std::printf("wrote %d datagrams to %s\n", files, dir.c_str());
  return ok ? 0 : 1;
}
