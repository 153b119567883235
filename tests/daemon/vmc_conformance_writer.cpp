// Writes VMC datagrams (and one message with every OSC argument type) to
// files, each with a JSON manifest of what liblo reads in it, for
// tests/daemon/vmc-osc-conformance/check.mjs to decode with a second
// independent OSC implementation (osc.js) and compare field by field.
// Usage: vmc_conformance_writer <out-dir>
#include <array>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "daemon/outputs/vmc/osc_message.hpp"
#include "daemon/outputs/vmc/vmc_encoder.hpp"
#include "tests/daemon/liblo_osc_reader.hpp"
#include "tests/daemon/osc_every_type.hpp"
#include "tests/daemon/output_test_support.hpp"

namespace {

using namespace demtrack::daemon;

std::string json_string(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string number(double d) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", d);
  return buf;
}

// The manifest is liblo's view of the bytes; osc_liblo_conformance_test
// pins liblo's view to the values our encoder was given.
std::string manifest(const test::LoPacket& p) {
  std::string j = "{\"is_bundle\":" + std::string(p.is_bundle ? "true" : "false") +
                  ",\"time_tag_hi\":" + std::to_string(p.time_tag >> 32) +
                  ",\"time_tag_lo\":" + std::to_string(p.time_tag & 0xffffffffu) +
                  ",\"messages\":[";
  for (std::size_t m = 0; m < p.messages.size(); ++m) {
    const auto& msg = p.messages[m];
    j += (m ? "," : "") + std::string("{\"address\":") + json_string(msg.address) + ",\"args\":[";
    for (std::size_t a = 0; a < msg.args.size(); ++a) {
      const char t = msg.type_tags[a];
      j += (a ? "," : "") + std::string("{\"type\":\"") + t + "\",\"value\":";
      const auto& v = msg.args[a];
      if (t == 'i')
        j += std::to_string(std::get<std::int32_t>(v));
      else if (t == 'f')
        j += number(std::get<float>(v));
      else if (t == 's')
        j += json_string(std::get<std::string>(v));
      else if (t == 'h')
        j += "\"" + std::to_string(std::get<std::int64_t>(v)) + "\"";
      else if (t == 'd')
        j += number(std::get<double>(v));
      else if (t == 't') {
        const auto tt = std::get<test::LoTimeTag>(v).value;
        j += "[" + std::to_string(tt >> 32) + "," + std::to_string(tt & 0xffffffffu) + "]";
      } else if (t == 'b') {
        j += "[";
        const auto& b = std::get<std::vector<std::uint8_t>>(v);
        for (std::size_t k = 0; k < b.size(); ++k) j += (k ? "," : "") + std::to_string(b[k]);
        j += "]";
      } else {
        j += std::get<bool>(v) ? "true" : "false";
      }
      j += "}";
    }
    j += "]}";
  }
  return j + "]}";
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
