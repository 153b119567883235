#include "daemon/cli/replay_command.hpp"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <memory>
#include <vector>

#include "daemon/cli/progress_bar.hpp"
#include "daemon/cli/view_wiring.hpp"
#include "daemon/outputs/dem_stream/dem_stream_sink.hpp"
#include "daemon/outputs/vmc/vmc_sink.hpp"
#include "daemon/station/calibration_status.hpp"
#include "daemon/station/replay_station_source.hpp"
#include "daemon/station/sink_runner.hpp"
#include "daemon/status/status_json.hpp"
#include "sim/mcap/mcap_reader.hpp"
#include "sim/recording/replay_source.hpp"

namespace demtrack::daemon {

int run_replay_command(const ReplayCommandOptions& o, std::ostream& out, std::ostream& err) {
  if (!(o.speed >= 0) || !std::isfinite(o.speed)) {
    err << "demtrack replay: --speed must be ≥ 0 (0 = as fast as possible)\n";
    return 1;
  }
  if (!(o.seek_s >= 0) || !std::isfinite(o.seek_s)) {
    err << "demtrack replay: --seek must be ≥ 0 s\n";
    return 1;
  }
  sim::ReplayOptions ro;
  ro.speed = o.speed;
  ro.loop = o.loop;
  std::string error;
  // Opened here, not by open_file(): a file that is not MCAP at all is
  // said to be so, not reported as lacking the pipeline's metadata.
  // Streaming: opened from the summary, chunks read as the replay reaches
  // them (constant memory at any length).
  ro.reader.streaming = true;
  auto reader = std::make_shared<const mcap::Reader>(mcap::Reader::open_file(o.file, ro.reader));
  if (!reader->readable()) {
    err << "demtrack replay: " << o.file << ": " << unreadable_recording_reason(*reader) << '\n';
    return 1;
  }
  auto src = sim::ReplaySource::open(reader, ro, error);
  if (!src) {
    err << "demtrack replay: " << o.file << ": " << error << '\n';
    return 1;
  }
  const skel::Skeleton& skeleton = src->pipeline().fuser().skeleton();
  std::vector<std::unique_ptr<SinkRunner>> runners;
  if (o.vmc) {
    VmcOptions v;
    v.address = o.vmc_address;
    v.port = o.vmc_port;
    auto sink = make_vmc_sink(v, skeleton, error);
    if (!sink) {
      err << "demtrack replay: VMC output: " << error << '\n';
      return 1;
    }
    runners.push_back(std::make_unique<SinkRunner>(std::move(sink)));
  }
  if (o.dem_port != 0) {
    DemStreamOptions d;
    d.port = o.dem_port;
    auto sink = make_dem_stream_sink(d, skeleton, error);
    if (!sink) {
      err << "demtrack replay: DEM stream output: " << error << '\n';
      return 1;
    }
    runners.push_back(std::make_unique<SinkRunner>(std::move(sink)));
  }
  std::uint64_t frames = 0;
  std::unique_ptr<ViewServer> view;
  if (o.view) {
    ViewOptions vo;
    vo.address = o.view_address;
    vo.port = o.view_port;
    view = start_replay_view(vo, skeleton, error);
    if (view) {
      err << "demtrack replay: live view at " << view->url() << '\n';
    } else {
      err << "demtrack replay: " << error << " (playing without the live view)\n";
    }
  }
  // The page's status: what a replay knows (the recorded devices, the
  // recording's calibration as it replays, frames, outputs), a few times a second.
  auto next_status = std::chrono::steady_clock::now();
  const auto publish_view_status = [&](std::int64_t t_ns) {
    const auto now = std::chrono::steady_clock::now();
    if (!view || now < next_status) return;
    next_status = now + std::chrono::milliseconds(250);
    StationStatus s;
    s.source = "replay";
    s.config_file = o.file;
    s.frames = frames;
    for (const auto& [slot, device_id] : src->recorded().attached) {
      DeviceStatus d;
      d.slot = slot;
      d.device_id = device_id;
      d.state = "recorded";
      s.devices.push_back(std::move(d));
    }
    s.calibration = calibration_status(src->pipeline(), t_ns);
    for (const auto& r : runners) s.outputs.push_back(r->status());
    for (auto& v : view->status()) s.outputs.push_back(std::move(v));
    view->publish_status(to_json(s));
  };
  const std::int64_t seek_ns = static_cast<std::int64_t>(std::llround(o.seek_s * 1e9));
  if (seek_ns > 0) src->seek(src->start_ns() + seek_ns);

  const std::int64_t span_ns = std::max<std::int64_t>(1, src->end_ns() - src->start_ns());
  const std::int64_t lap_ns = src->lap() > 0 ? src->lap() : span_ns;
  std::size_t pass = 0;
  std::int64_t last_t = src->start_ns();
  const InterruptRequest interrupt;
  auto bar = std::make_unique<ProgressBar>(err, "replay", o.progress);
  const auto detail = [&](std::int64_t at_ns) {
    return seconds_of(at_ns) + " / " + seconds_of(span_ns) + ", " + std::to_string(frames) +
           " frames" + (o.loop ? ", pass " + std::to_string(pass + 1) : std::string());
  };
  const auto on_frame = [&](const fusion::Frame& f) {
    if (!runners.empty()) {  // one copy for all outputs; none without outputs
      auto shared = std::make_shared<const fusion::Frame>(f);
      for (auto& r : runners) r->offer(shared);
    }
    if (view) {
      view->offer_frame(f);
      publish_view_status(f.t_ns);
    }
    ++frames;
    last_t = f.t_ns;
    if (InterruptRequest::requested()) src->pause();  // run() returns after this entry
    if (!o.progress) return;
    const std::int64_t since = f.t_ns - src->start_ns();
    const auto this_pass = static_cast<std::size_t>(std::max<std::int64_t>(0, since) / lap_ns);
    if (this_pass != pass) {
      // --loop: each pass ends on a full bar, the next starts a new line.
      bar->finish(1.0, detail(span_ns));
      pass = this_pass;
      bar = std::make_unique<ProgressBar>(err, "replay", o.progress);
    }
    const std::int64_t at = since - static_cast<std::int64_t>(pass) * lap_ns;
    bar->update(static_cast<double>(at) / static_cast<double>(span_ns), detail(at));
  };
  src->run(on_frame);
  const bool interrupted = InterruptRequest::requested();
  const std::int64_t reached = last_t - src->start_ns() - static_cast<std::int64_t>(pass) * lap_ns;
  if (interrupted) {
    bar->finish(static_cast<double>(reached) / static_cast<double>(span_ns), detail(reached));
  } else {
    bar->finish(1.0, detail(span_ns));  // the true end, whatever the last redraw showed
  }
  for (auto& r : runners) r->stop();
  if (view) view->stop();
  out << "demtrack replay: " << o.file << ": " << src->packets() << " packets, " << frames
      << " frames";
  for (const auto& r : runners) {
    const SinkStats s = r->sink().stats();
    out << "; " << r->sink().name() << ": " << s.messages << " messages";
    if (s.errors > 0) out << ", " << s.errors << " send errors";
  }
  out << '\n';
  if (interrupted) {
    err << "demtrack replay: interrupted at " << seconds_of(std::max<std::int64_t>(0, reached))
        << " of " << seconds_of(span_ns) << (o.loop ? " in pass " + std::to_string(pass + 1) : "")
        << "\n";
    return kExitInterrupted;
  }
  if (src->reader_error_count() > 0) {
    err << "demtrack replay: " << o.file << ": damaged (" << src->reader_error_count()
        << " errors), played up to the damage\n";
    return 2;
  }
  return 0;
}

void add_replay_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<ReplayCommandOptions>();
  CLI::App* cmd =
      app.add_subcommand("replay", "Play a recording through the pipeline into the outputs");
  cmd->add_option("file", opts->file, "the .mcap recording")->required();
  cmd->add_option("--speed", opts->speed, "× real time; 0 = as fast as possible");
  cmd->add_option("--seek", opts->seek_s, "start this many seconds into the recording");
  cmd->add_flag("--loop", opts->loop, "start again at the end");
  cmd->add_option("--vmc-address", opts->vmc_address, "VMC receiver address");
  cmd->add_option("--vmc-port", opts->vmc_port, "VMC receiver port");
  cmd->add_flag("!--no-vmc", opts->vmc, "no VMC output");
  cmd->add_option("--dem-port", opts->dem_port, "also send the native DEM stream to this UDP port");
  opts->view = true;
  cmd->add_flag("!--no-view", opts->view, "no live page");
  cmd->add_option("--view-address", opts->view_address, "live page: address to bind (numeric)");
  cmd->add_option("--view-port", opts->view_port, "live page: TCP port (0 = any free one)");
  cmd->footer(
      "Progress on stderr when it is a terminal (with --loop, one bar per pass). The live page "
      "(the Agent, its outputs) is served at http://127.0.0.1:8080/ unless --no-view.\n"
      "Exit codes: 0 played to the end; 1 bad arguments, unreadable recording or output; "
      "2 played, but the recording was damaged; 130 interrupted (Ctrl-C or SIGTERM), after "
      "the summary of what was played.");
  cmd->callback([opts, &exit_code] {
    opts->progress = stderr_is_terminal();
    exit_code = run_replay_command(*opts, std::cout, std::cerr);
  });
}

}  // namespace demtrack::daemon
