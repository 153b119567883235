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
  const mcap::Reader r = mcap::Reader::open_file(o.input);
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
  std::vector<sim::BvhPose> poses;
  std::uint64_t bad = 0, seen = 0;
  std::string first_bad;
  {
    ProgressBar reading(err, "reading", bar_on);
    r.for_each_message(mcap::Order::log_time, [&](const mcap::MessageRef& m) {
      reading.update(of_all(++seen), std::to_string(poses.size()) + " frames");
      if (InterruptRequest::requested()) return false;
      if (!m.channel || m.channel->topic != "/frames") return true;
      std::string why;
      auto f = mcap::decode_frame(m.channel->message_encoding, m.data, why);
      std::optional<sim::BvhPose> p;
      if (f) p = sim::bvh_pose(*f, s, why);
      if (!p || (!poses.empty() && p->t_ns < poses.back().t_ns)) {
        if (bad++ == 0)
          first_bad = "frame at log time " + std::to_string(m.log_time) + ": " +
                      (p ? std::string("out of time order") : why);
        return true;
      }
      poses.push_back(std::move(*p));
      return true;
    });
    reading.finish(of_all(seen), std::to_string(poses.size()) + " frames");
  }
  if (InterruptRequest::requested()) {
    err << "export-bvh: interrupted after reading " << poses.size() << " frames (" << seen << " of "
        << stats.message_count << " messages); nothing written\n";
    return kExitInterrupted;
  }
  if (poses.empty()) {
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
    ok = sim::write_bvh(file, s, poses, bo, why, progress);
  }
  if (!ok) {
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
  const double span = static_cast<double>(poses.back().t_ns - poses.front().t_ns) * 1e-9;
  out << "wrote " << o.output << ": " << written << " frames over " << span << " s at " << o.rate_hz
      << " Hz (from " << poses.size() << " recorded frames)\n";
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
