#include "daemon/cli/export_bvh_command.hpp"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <ostream>
#include <sstream>
#include <system_error>

#include "daemon/cli/progress_bar.hpp"
#include "sim/bvh/bvh_export.hpp"
#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_writer.hpp"
#include "sim/recording/recorded_pipeline.hpp"

namespace demtrack::daemon {

namespace {

// The body measurements the recording's pipeline used (defaults if absent).
skel::BodyMeasurements recorded_body(const mcap::Reader& r) {
  skel::BodyMeasurements b;
  for (const auto& m : r.metadata()) {
    if (m.metadata.name != sim::kPipelineMetadata) continue;
    const auto get = [&](const char* key) -> std::optional<double> {
      const auto it = m.metadata.metadata.find(key);
      if (it == m.metadata.metadata.end()) return std::nullopt;
      double v = 0;
      const auto res = std::from_chars(it->second.data(), it->second.data() + it->second.size(), v);
      if (res.ec != std::errc{} || !std::isfinite(v)) return std::nullopt;
      return v;
    };
    skel::BodyMeasurements c;
    if (const auto h = get("body.height")) c.height = *h;
    c.shoulder_width = get("body.shoulder_width");
    c.upper_arm = get("body.upper_arm");
    c.forearm = get("body.forearm");
    c.hand_length = get("body.hand_length");
    c.hand_breadth = get("body.hand_breadth");
    if (!skel::validate(c)) b = c;  // implausible values: keep the defaults
  }
  return b;
}

}  // namespace

int run_export_bvh(const ExportBvhOptions& o, std::ostream& out, std::ostream& err) {
  // Streaming: constant memory at any length. The recording is read twice:
  // once for the first and last frame times (the BVH header states the
  // frame count first), once to write the frames as they come.
  mcap::ReaderOptions ro;
  ro.streaming = true;
  const mcap::Reader r = mcap::Reader::open_file(o.input, ro);
  if (!r.readable()) {
    err << o.input << ": " << r.first_error() << "\n";
    return 1;
  }
  const skel::Skeleton s = skel::Skeleton::from_measurements(recorded_body(r));
  const bool bar_on = o.progress.value_or(stderr_is_terminal());
  const InterruptRequest interrupt;
  const mcap::Statistics& stats = r.summary() && r.summary()->statistics && r.ok()
                                      ? *r.summary()->statistics
                                      : r.scanned_statistics();
  const auto of_all = [&](std::uint64_t n) {
    return static_cast<double>(n) /
           static_cast<double>(std::max<std::uint64_t>(1, stats.message_count));
  };
  // Every readable pose on /frames in time order to `take` (false stops),
  // `seen(messages read)` after each message. Returns the messages read.
  std::uint64_t bad = 0;
  std::string first_bad;
  const auto each_pose = [&](const std::function<bool(const sim::BvhPose&)>& take,
                             const std::function<void(std::uint64_t)>& seen) {
    std::optional<std::int64_t> last_t;
    std::uint64_t n = 0;
    bad = 0;
    r.for_each_message(mcap::Order::log_time, [&](const mcap::MessageRef& m) {
      seen(++n);
      if (InterruptRequest::requested()) return false;
      if (!m.channel || m.channel->topic != "/frames") return true;
      std::string why;
      auto f = mcap::decode_frame(m.channel->message_encoding, m.data, why);
      std::optional<sim::BvhPose> p;
      if (f) p = sim::bvh_pose(*f, s, why);
      if (!p || (last_t && p->t_ns < *last_t)) {
        if (bad++ == 0)
          first_bad = "frame at log time " + std::to_string(m.log_time) + ": " +
                      (p ? std::string("out of time order") : why);
        return true;
      }
      last_t = p->t_ns;
      return take(*p);
    });
    return n;
  };

  std::uint64_t poses = 0;
  std::int64_t first_ns = 0;
  std::int64_t last_ns = 0;
  std::uint64_t read = 0;
  {
    ProgressBar reading(err, "reading", bar_on);
    read = each_pose(
        [&](const sim::BvhPose& p) {
          if (poses++ == 0) first_ns = p.t_ns;
          last_ns = p.t_ns;
          return true;
        },
        [&](std::uint64_t n) { reading.update(of_all(n), std::to_string(poses) + " frames"); });
    reading.finish(of_all(read), std::to_string(poses) + " frames");
  }
  if (InterruptRequest::requested()) {
    err << "export-bvh: interrupted after reading " << poses << " frames (" << read << " of "
        << stats.message_count << " messages); nothing written\n";
    return kExitInterrupted;
  }
  if (poses == 0) {
    err << o.input << ": no readable frames on /frames"
        << (r.ok() ? std::string() : " (" + r.first_error() + ")") << "\n";
    return 1;
  }
  std::ofstream file(o.output, std::ios::binary | std::ios::trunc);
  if (!file) {
    err << o.output << ": cannot open for writing: " << mcap::errno_text(errno) << "\n";
    return 1;
  }
  sim::BvhExportOptions bo;
  bo.rate_hz = o.rate_hz;
  bo.xyz = o.xyz;
  bo.units_per_metre = o.cm ? 100 : 1;
  std::string why;
  std::size_t written = 0;
  bool ok = false;
  {
    ProgressBar writing(err, "writing", bar_on);
    const auto progress = [&](std::size_t done, std::size_t total) {
      written = done;
      const std::string detail = std::to_string(done) + "/" + std::to_string(total) + " BVH frames";
      if (done == total) {
        writing.finish(1.0, detail);
      } else {
        writing.update(static_cast<double>(done) / static_cast<double>(total), detail);
      }
    };
    sim::BvhWriter bvh(file, s, bo, progress);
    ok = bvh.begin(first_ns, last_ns, why);
    if (ok) {
      each_pose([&](const sim::BvhPose& p) { return ok = bvh.add(p, why); }, [](std::uint64_t) {});
    }
    ok = ok && !InterruptRequest::requested() && bvh.finish(why);
  }
  if (!ok && !InterruptRequest::requested()) {
    err << o.output << ": " << why << "\n";
    return 1;
  }
  file.close();
  if (!file) {
    err << o.output << ": write failed\n";
    return 1;
  }
  if (InterruptRequest::requested()) {
    // A BVH states its frame count first: a file cut at Ctrl-C would lie.
    std::error_code ec;
    std::filesystem::remove(o.output, ec);
    err << "export-bvh: interrupted while writing " << o.output << " (" << written
        << " BVH frames); the partial file was removed\n";
    return kExitInterrupted;
  }
  const double span = static_cast<double>(last_ns - first_ns) * 1e-9;
  out << "wrote " << o.output << ": " << written << " frames over " << span << " s at " << o.rate_hz
      << " Hz (from " << poses << " recorded frames)\n";
  if (bad > 0) out << "skipped " << bad << " unreadable frame(s); first: " << first_bad << "\n";
  if (!r.ok()) {
    err << o.input << ": damaged recording, exported what was readable: " << r.first_error()
        << "\n";
    return 2;
  }
  return 0;
}

void add_export_bvh_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<ExportBvhOptions>();
  CLI::App* cmd = app.add_subcommand(
      "export-bvh",
      "Export a recording's fused frames (/frames) as BVH (arm and hand hierarchy, Y up, "
      "degrees) for Blender or MotionBuilder.\n"
      "Progress on stderr when it is a terminal.\n"
      "Exit codes: 0 written, 1 nothing written (no frames, unreadable input or output), "
      "2 written from a damaged recording, 130 interrupted (Ctrl-C or SIGTERM; nothing is left "
      "written: a BVH states its frame count first).");
  cmd->add_option("FILE", opts->input, "MCAP recording with a /frames channel")->required();
  cmd->add_option("OUT", opts->output, "BVH file to write")->required();
  cmd->add_option("--rate", opts->rate_hz, "BVH frame rate, Hz (default 60)")
      ->check(CLI::Range(0.001, 10000.0));
  cmd->add_flag("--xyz", opts->xyz, "Xrotation Yrotation Zrotation channels (default ZXY)");
  cmd->add_flag("--cm", opts->cm, "positions in centimetres (default metres)");
  cmd->callback([opts, &exit_code] {
    std::ostringstream out;
    // stderr directly: the progress bar must show while the export runs.
    exit_code = run_export_bvh(*opts, out, std::cerr);
    std::fputs(out.str().c_str(), stdout);
  });
}

}  // namespace demtrack::daemon
