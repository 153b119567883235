#include "daemon/cli/export_bvh_command.hpp"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <ostream>
#include <sstream>
#include <system_error>

#include "sim/bvh/bvh_export.hpp"
#include "sim/mcap/mcap_reader.hpp"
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
  std::vector<sim::BvhPose> poses;
  std::uint64_t bad = 0;
  std::string first_bad;
  r.for_each_message(mcap::Order::log_time, [&](const mcap::MessageRef& m) {
    if (!m.channel || m.channel->topic != "/frames") return true;
    std::string why;
    auto f = mcap::decode_frame(m.data, why);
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
  if (poses.empty()) {
    err << o.input << ": no readable frames on /frames"
        << (r.ok() ? std::string() : " (" + r.first_error() + ")") << "\n";
    return 1;
  }
  std::ofstream file(o.output, std::ios::binary | std::ios::trunc);
  if (!file) {
    err << o.output << ": cannot open for writing\n";
    return 1;
  }
  const bool bar = o.progress.value_or(isatty(STDERR_FILENO) == 1);
  sim::BvhExportOptions bo;
  bo.rate_hz = o.rate_hz;
  bo.xyz = o.xyz;
  bo.units_per_metre = o.cm ? 100 : 1;
  std::string why;
  const auto progress = [&](std::size_t done, std::size_t total) {
    if (!bar) return;
    constexpr int kWidth = 40;
    const int filled = static_cast<int>(kWidth * done / (total ? total : 1));
    err << "\r[" << std::string(static_cast<std::size_t>(filled), '#')
        << std::string(static_cast<std::size_t>(kWidth - filled), '.') << "] " << done << "/"
        << total << (done == total ? "\n" : "") << std::flush;
  };
  if (!sim::write_bvh(file, s, poses, bo, why, progress)) {
    err << o.output << ": " << why << "\n";
    return 1;
  }
  file.close();
  if (!file) {
    err << o.output << ": write failed\n";
    return 1;
  }
  const double span = static_cast<double>(poses.back().t_ns - poses.front().t_ns) * 1e-9;
  out << "wrote " << o.output << ": " << poses.size() << " frames over " << span << " s at "
      << o.rate_hz << " Hz\n";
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
      "Exit codes: 0 written, 1 nothing written (no frames, unreadable input or output), "
      "2 written from a damaged recording.");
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
