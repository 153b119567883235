// Our OSC encoder against liblo's on one VMC frame as the daemon sends
// it, to decide whether ours earns its place (the rule: keep ours only
// where it is measured faster on the path that matters, the per-frame
// encode; the figures are in osc_message.hpp). Our decoder was measured
// here too (commit f34d5e0: 7.3 us per frame against liblo's 13.1 us) and
// then deleted: only tests read OSC, and they now read it with liblo.
//
// The frame: vmc::Encoder's output for a random performer frame (root, 41
// bones of two arms and hands, /VMC/Ext/OK, /VMC/Ext/T; no blendshapes),
// split into datagrams below kMaxDatagram. liblo reads those datagrams
// once, and both encoders then write the same messages with the same
// split rule from that one list, so only the OSC layer is timed; the
// setup checks that liblo's bytes are ours, byte for byte.
//
//   build/release/bench/daemon/osc_bench --benchmark_repetitions=5
//       --benchmark_report_aggregates_only=true   (one command line)
#include <benchmark/benchmark.h>
#include <lo/lo.h>

#include <cstring>
#include <deque>
#include <string>
#include <vector>

#include "daemon/outputs/vmc/osc_message.hpp"
#include "daemon/outputs/vmc/vmc_encoder.hpp"
#include "tests/daemon/liblo_osc_reader.hpp"
#include "tests/daemon/output_test_support.hpp"

namespace {

using namespace demtrack;
using demtrack::daemon::vmc::kMaxDatagram;

// One message as both encoders get it; string arguments point into
// VmcFrame::strings (NUL-terminated, as liblo needs them).
struct Message {
  std::string address;
  std::vector<daemon::osc::Arg> args;
};

struct VmcFrame {
  std::vector<std::vector<std::uint8_t>> datagrams;  // vmc::Encoder's bytes
  std::vector<Message> messages;                     // liblo's reading of them
  std::deque<std::string> strings;                   // stable addresses
};

const VmcFrame& vmc_frame() {
  static const VmcFrame frame = [] {
    VmcFrame f;
    const auto skeleton = skel::Skeleton::from_measurements({});
    daemon::vmc::Encoder encoder(daemon::VmcOptions::Mode::performer, skeleton);
    encoder.encode(daemon::test::random_frame(skeleton, 1), 12.5,
                   daemon::vmc::CalibrationState::calibrated);
    for (std::size_t i = 0; i < encoder.datagram_count(); ++i) {
      const auto d = encoder.datagram(i);
      f.datagrams.emplace_back(d.begin(), d.end());
      const auto read = daemon::test::liblo_read(d);
      if (!read.packet) continue;
      for (const auto& lm : read.packet->messages) {
        Message m;
        m.address = lm.address;
        for (const auto& a : lm.args) {
          if (const auto* s = std::get_if<std::string>(&a)) {
            f.strings.push_back(*s);
            m.args.emplace_back(daemon::osc::Str{f.strings.back()});
          } else if (const auto* x = std::get_if<float>(&a)) {
            m.args.emplace_back(*x);
          } else if (const auto* n = std::get_if<std::int32_t>(&a)) {
            m.args.emplace_back(*n);
          }
        }
        f.messages.push_back(std::move(m));
      }
    }
    return f;
  }();
  return frame;
}

// Ours, as vmc_encoder.cpp's Packer uses it: one reused byte vector,
// datagram ends recorded.
void encode_ours(const std::vector<Message>& messages, std::vector<std::uint8_t>& bytes,
                 std::vector<std::size_t>& ends) {
  bytes.clear();
  ends.clear();
  daemon::osc::BundleWriter writer(bytes);
  bool open = false;
  for (const Message& m : messages) {
    const std::size_t element = 4 + daemon::osc::message_size(m.address, m.args);
    if (open && writer.size() + element >= kMaxDatagram && writer.elements() > 0) {
      ends.push_back(bytes.size());
      open = false;
    }
    if (!open) {
      writer.begin(daemon::osc::kImmediately);
      open = true;
    }
    writer.add(m.address, m.args);
  }
  ends.push_back(bytes.size());
}

// liblo, the fastest way it offers: lo_message/lo_bundle per frame (its
// messages cannot be refilled in place) serialised by lo_bundle_serialise
// straight into the caller's reused buffer; the same split rule.
void encode_liblo(const std::vector<Message>& messages, std::vector<std::uint8_t>& bytes,
                  std::vector<std::size_t>& ends) {
  ends.clear();
  std::size_t used = 0;
  lo_bundle bundle = nullptr;
  auto flush = [&] {
    std::size_t n = 0;
    lo_bundle_serialise(bundle, bytes.data() + used, &n);
    used += n;
    ends.push_back(used);
    lo_bundle_free_recursive(bundle);
    bundle = nullptr;
  };
  for (const Message& m : messages) {
    lo_message msg = lo_message_new();
    for (const daemon::osc::Arg& a : m.args) {
      if (const auto* f = std::get_if<float>(&a)) {
        lo_message_add_float(msg, *f);
      } else if (const auto* s = std::get_if<daemon::osc::Str>(&a)) {
        lo_message_add_string(msg, s->value.data());  // NUL-terminated: VmcFrame::strings
      } else if (const auto* i = std::get_if<std::int32_t>(&a)) {
        lo_message_add_int32(msg, *i);
      }
    }
    const std::size_t element = 4 + lo_message_length(msg, m.address.c_str());
    if (bundle != nullptr && lo_bundle_length(bundle) + element >= kMaxDatagram &&
        lo_bundle_count(bundle) > 0) {
      flush();
    }
    if (bundle == nullptr) bundle = lo_bundle_new(LO_TT_IMMEDIATE);
    lo_bundle_add_message(bundle, m.address.c_str(), msg);
  }
  flush();
}

bool same_datagrams(const std::vector<std::uint8_t>& bytes, const std::vector<std::size_t>& ends,
                    const std::vector<std::vector<std::uint8_t>>& want) {
  if (ends.size() != want.size()) return false;
  std::size_t begin = 0;
  for (std::size_t i = 0; i < ends.size(); ++i) {
    if (ends[i] - begin != want[i].size() ||
        std::memcmp(bytes.data() + begin, want[i].data(), want[i].size()) != 0) {
      return false;
    }
    begin = ends[i];
  }
  return true;
}

template <auto Encode>
void BM_EncodeVmcFrame(benchmark::State& state) {
  const VmcFrame& frame = vmc_frame();
  std::vector<std::uint8_t> bytes(8 * kMaxDatagram);
  std::vector<std::size_t> ends;
  Encode(frame.messages, bytes, ends);
  if (!same_datagrams(bytes, ends, frame.datagrams)) {
    state.SkipWithError("bytes differ from vmc::Encoder's");
    return;
  }
  for (auto _ : state) {
    Encode(frame.messages, bytes, ends);
    benchmark::DoNotOptimize(bytes.data());
    benchmark::ClobberMemory();
  }
  state.counters["datagrams"] = static_cast<double>(ends.size());
  state.counters["messages"] = static_cast<double>(frame.messages.size());
  state.counters["bytes"] = static_cast<double>(ends.back());
}
BENCHMARK_TEMPLATE(BM_EncodeVmcFrame, encode_ours)->Name("Encode/ours");
BENCHMARK_TEMPLATE(BM_EncodeVmcFrame, encode_liblo)->Name("Encode/liblo");

// For scale: the whole vmc::Encoder::encode (bone poses and OSC).
void BM_VmcEncoderWholeFrame(benchmark::State& state) {
  const auto skeleton = skel::Skeleton::from_measurements({});
  daemon::vmc::Encoder encoder(daemon::VmcOptions::Mode::performer, skeleton);
  const fusion::Frame f = daemon::test::random_frame(skeleton, 1);
  for (auto _ : state) {
    encoder.encode(f, 12.5, daemon::vmc::CalibrationState::calibrated);
    benchmark::DoNotOptimize(encoder.datagram(0).data());
  }
}
BENCHMARK(BM_VmcEncoderWholeFrame)->Name("Encode/vmc_encoder_whole");

}  // namespace
