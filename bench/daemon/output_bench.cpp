// Cost of the Agent outputs' encoding per frame (no socket I/O): the VMC
// bundles (performer: 41 bones; assistant: 32) and the DEM stream parts.
#include <benchmark/benchmark.h>

#include <random>

#include "bench/daemon/bench_frame.hpp"
#include "client/demtrack_client.hpp"
#include "daemon/outputs/dem_stream/dem_stream_sink.hpp"
#include "daemon/outputs/vmc/vmc_encoder.hpp"
#include "fusion/dem.hpp"

namespace {

using namespace demtrack;

using bench::bench_frame;

void BM_VmcEncode(benchmark::State& state) {
  const auto skeleton = skel::Skeleton::from_measurements({});
  const auto mode = state.range(0) == 0 ? daemon::VmcOptions::Mode::performer
                                        : daemon::VmcOptions::Mode::assistant;
  daemon::vmc::Encoder encoder(mode, skeleton);
  const fusion::Frame f = bench_frame(skeleton);
  std::size_t bytes = 0;
  for (auto _ : state) {
    encoder.encode(f, 1.5, daemon::vmc::CalibrationState::calibrated);
    bytes = 0;
    for (std::size_t i = 0; i < encoder.datagram_count(); ++i) bytes += encoder.datagram(i).size();
    benchmark::DoNotOptimize(bytes);
  }
  state.counters["datagrams"] = static_cast<double>(encoder.datagram_count());
  state.counters["bytes"] = static_cast<double>(bytes);
  state.SetLabel(state.range(0) == 0 ? "performer" : "assistant");
}
BENCHMARK(BM_VmcEncode)->Arg(0)->Arg(1);

void BM_DemStreamEncode(benchmark::State& state) {
  const auto skeleton = skel::Skeleton::from_measurements({});
  const fusion::Frame f = bench_frame(skeleton);
  client::Frame cf;
  std::vector<std::uint8_t> bytes;
  std::vector<std::size_t> ends;
  const std::size_t max = state.range(0) == 0 ? client::kMaxUdpDatagram : 0;
  for (auto _ : state) {
    daemon::to_stream_frame(f, cf);
    client::encode(cf, max, bytes, ends);
    benchmark::DoNotOptimize(bytes.data());
  }
  state.counters["datagrams"] = static_cast<double>(ends.size());
  state.counters["bytes"] = static_cast<double>(bytes.size());
  state.SetLabel(state.range(0) == 0 ? "udp parts" : "unix whole");
}
BENCHMARK(BM_DemStreamEncode)->Arg(0)->Arg(1);

void BM_DemStreamReassemble(benchmark::State& state) {
  const auto skeleton = skel::Skeleton::from_measurements({});
  client::Frame cf;
  daemon::to_stream_frame(bench_frame(skeleton), cf);
  std::vector<std::uint8_t> bytes;
  std::vector<std::size_t> ends;
  client::Reassembler r;
  for (auto _ : state) {
    client::encode(cf, client::kMaxUdpDatagram, bytes, ends);
    std::size_t begin = 0;
    for (const std::size_t end : ends) {
      benchmark::DoNotOptimize(r.feed(bytes.data() + begin, end - begin));
      begin = end;
    }
    ++cf.stream_seq;
  }
  state.SetLabel("encode + client reassembly, 11 parts");
}
BENCHMARK(BM_DemStreamReassemble);

}  // namespace
