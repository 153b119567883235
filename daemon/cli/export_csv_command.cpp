#include "daemon/cli/export_csv_command.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <numbers>
#include <ostream>
#include <sstream>

#include "daemon/cli/progress_bar.hpp"
#include "fusion/frame.hpp"
#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_writer.hpp"
#include "sim/recording/recording.hpp"

namespace demtrack::daemon {

namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;
constexpr std::string_view kEol = "\r\n";
// Values per joint: rotation vector (3), angle, angular velocity (3).
constexpr std::size_t kValues = 7;

using Values = std::array<double, kValues>;

Values values_of(const mcap::JointState& j) {
  const double angle =
      std::sqrt(j.pose[0] * j.pose[0] + j.pose[1] * j.pose[1] + j.pose[2] * j.pose[2]);
  return {j.pose[0] * kDeg,     j.pose[1] * kDeg,     j.pose[2] * kDeg,    angle * kDeg,
          j.velocity[0] * kDeg, j.velocity[1] * kDeg, j.velocity[2] * kDeg};
}

void put_number(std::string& line, double v) {
  std::array<char, 48> buf{};
  const int n = std::snprintf(buf.data(), buf.size(), "%.6f", v);
  line.append(buf.data(), static_cast<std::size_t>(std::max(0, n)));
}

// A frame waiting for a truth of its time (both are logged at the frame's
// time, so once a later log time arrives no truth can come for it).
struct Pending {
  mcap::FrameRecord frame;
  std::optional<mcap::FrameRecord> truth;
};

class CsvWriter {
 public:
  CsvWriter(std::ostream& file, bool with_truth) : file_(file), with_truth_(with_truth) {}

  /// Picks the columns from the first frame's joint names; false with
  /// `error` for a requested joint the recording does not have.
  bool start(const mcap::FrameRecord& first, const std::vector<std::string>& wanted,
             std::string& error) {
    t0_ = first.t_ns;
    std::map<std::string, std::size_t> index;
    for (std::size_t i = 0; i < first.joints.size(); ++i) index[first.joints[i].name] = i;
    if (wanted.empty()) {
      for (std::size_t i = 0; i < first.joints.size(); ++i) columns_.push_back(i);
    } else {
      for (const std::string& w : wanted) {
        const auto it = index.find(w);
        if (it == index.end()) {
          error = "unknown joint '" + w + "'; the recording has:";
          for (std::size_t i = 0; i < first.joints.size(); ++i)
            error += (i == 0 ? " " : ", ") + first.joints[i].name;
          return false;
        }
        columns_.push_back(it->second);
      }
    }
    std::string line = "t_s,t_ns";
    static constexpr std::array<const char*, kValues> kNames = {
        "rx_deg", "ry_deg", "rz_deg", "angle_deg", "wx_dps", "wy_dps", "wz_dps"};
    for (const std::size_t c : columns_) {
      const std::string& n = first.joints[c].name;
      for (const char* v : kNames) line += "," + n + "." + v;
      line += "," + n + ".flags";
      if (with_truth_)
        for (const char* v : kNames) line += "," + n + ".true_" + v;
    }
    line += kEol;
    file_ << line;
    return true;
  }

  void row(const mcap::FrameRecord& f, const mcap::FrameRecord* truth) {
    std::string line;
    put_number(line, static_cast<double>(f.t_ns - t0_) * 1e-9);
    line += "," + std::to_string(f.t_ns);
    for (const std::size_t c : columns_) {
      if (c >= f.joints.size()) {  // a frame with fewer joints: empty cells
        line.append(kValues + 1 + (with_truth_ ? kValues : 0), ',');
        continue;
      }
      for (const double v : values_of(f.joints[c])) {
        line += ',';
        put_number(line, v);
      }
      line += "," + flag_names(f.joints[c].flags);
      if (!with_truth_) continue;
      const bool has = truth != nullptr && c < truth->joints.size();
      const Values tv = has ? values_of(truth->joints[c]) : Values{};
      for (const double v : tv) {
        line += ',';
        if (has) put_number(line, v);
      }
    }
    line += kEol;
    file_ << line;
    ++rows_;
    if (truth != nullptr) ++with_truth_rows_;
  }

  std::uint64_t rows() const { return rows_; }
  std::uint64_t rows_with_truth() const { return with_truth_rows_; }
  std::size_t joints() const { return columns_.size(); }

 private:
  std::ostream& file_;
  bool with_truth_;
  std::int64_t t0_ = 0;
  std::vector<std::size_t> columns_;
  std::uint64_t rows_ = 0;
  std::uint64_t with_truth_rows_ = 0;
};

}  // namespace

std::string flag_names(std::uint32_t flags) {
  std::string s;
  const auto add = [&](std::string_view name) {
    if (!s.empty()) s += '|';
    s += name;
  };
  if ((flags & 1U) != 0) add("valid");
  if ((flags & 2U) != 0) add("tracked");
  if ((flags & 4U) != 0) add("angular_velocity");
  if ((flags & 8U) != 0) add("linear_velocity");
  if ((flags & 16U) != 0) add("limit");
  const auto source = static_cast<std::uint8_t>((flags >> 8U) & 0xFFU);
  if (source <= static_cast<std::uint8_t>(fusion::PoseSource::fixed)) {
    add(fusion::to_string(static_cast<fusion::PoseSource>(source)));
  } else {
    add("source_" + std::to_string(source));
  }
  return s;
}

int run_export_csv(const ExportCsvOptions& o, std::ostream& out, std::ostream& err) {
  // Streaming: rows are written as their frames come (constant memory).
  mcap::ReaderOptions ro;
  ro.streaming = true;
  const mcap::Reader r = mcap::Reader::open_file(o.input, ro);
  if (!r.readable()) {
    err << o.input << ": " << r.first_error() << "\n";
    return 1;
  }
  // Log times are wall-clock; the frames carry CLOCK_MONOTONIC.
  std::string clock_error;
  const auto clock = mcap::read_clock(r, clock_error);
  if (!clock) {
    err << o.input << ": " << clock_error << "\n";
    return 1;
  }
  const std::int64_t offset = clock->offset_ns();
  bool has_truth = false;
  for (const auto& [id, c] : r.channels()) has_truth |= c.topic == "/ground_truth";
  std::ofstream file(o.output, std::ios::binary | std::ios::trunc);
  if (!file) {
    err << o.output << ": cannot open for writing: " << mcap::errno_text(errno) << "\n";
    return 1;
  }
  const mcap::Statistics& stats = r.summary() && r.summary()->statistics && r.ok()
                                      ? *r.summary()->statistics
                                      : r.scanned_statistics();
  const InterruptRequest interrupt;
  CsvWriter csv(file, has_truth);
  bool started = false;
  std::string error;
  std::map<std::int64_t, Pending> pending;  // by frame time; a few entries at most
  std::map<std::int64_t, mcap::FrameRecord> early_truth;
  std::uint64_t bad = 0, seen = 0;
  std::string first_bad;
  // Writes every pending frame older than `log_time` (all, at the end).
  const auto flush_before = [&](std::int64_t log_time) {
    while (!pending.empty() && pending.begin()->first < log_time) {
      const Pending& p = pending.begin()->second;
      csv.row(p.frame, p.truth ? &*p.truth : nullptr);
      pending.erase(pending.begin());
    }
    while (!early_truth.empty() && early_truth.begin()->first < log_time)
      early_truth.erase(early_truth.begin());
  };
  const auto progress_of = [&] {
    return static_cast<double>(seen) /
           static_cast<double>(std::max<std::uint64_t>(1, stats.message_count));
  };
  {
    ProgressBar bar(err, "export-csv", o.progress.value_or(stderr_is_terminal()));
    r.for_each_message(mcap::Order::log_time, [&](const mcap::MessageRef& m) {
      ++seen;
      bar.update(progress_of(), std::to_string(csv.rows()) + " rows");
      if (InterruptRequest::requested()) return false;
      if (!m.channel) return true;
      const bool is_frame = m.channel->topic == "/frames";
      const bool is_truth = m.channel->topic == "/ground_truth";
      const auto log_time = static_cast<std::int64_t>(m.log_time) - offset;
      if (started) flush_before(log_time);
      if (!is_frame && !is_truth) return true;
      std::string why;
      auto f = mcap::decode_frame(m.channel->message_encoding, m.data, why);
      if (!f) {
        if (bad++ == 0)
          first_bad = m.channel->topic + " at log time " + std::to_string(m.log_time) + ": " + why;
        return true;
      }
      if (is_truth) {
        if (auto it = pending.find(f->t_ns); it != pending.end()) {
          it->second.truth = std::move(*f);
        } else {
          early_truth[f->t_ns] = std::move(*f);
        }
        return true;
      }
      if (!started) {
        if (!csv.start(*f, o.joints, error)) return false;
        started = true;
      }
      Pending p{std::move(*f), std::nullopt};
      if (auto it = early_truth.find(p.frame.t_ns); it != early_truth.end()) {
        p.truth = std::move(it->second);
        early_truth.erase(it);
      }
      const std::int64_t t = p.frame.t_ns;
      pending[t] = std::move(p);
      return true;
    });
    if (started) flush_before(INT64_MAX);
    bar.finish(InterruptRequest::requested() ? progress_of() : 1.0,
               std::to_string(csv.rows()) + " rows");
  }
  file.close();
  if (!error.empty()) {
    err << "export-csv: " << error << "\n";
    std::remove(o.output.c_str());
    return 1;
  }
  if (!file) {
    err << o.output << ": write failed\n";
    return 1;
  }
  if (!started) {
    std::remove(o.output.c_str());
    err << o.input << ": no readable frames on /frames"
        << (r.ok() ? std::string() : " (" + r.first_error() + ")") << "\n";
    return 1;
  }
  out << "wrote " << o.output << ": " << csv.rows() << " rows of " << csv.joints() << " joints";
  if (has_truth) {
    out << ", " << csv.rows_with_truth() << " with ground truth";
  } else {
    out << ", no ground truth in the recording";
  }
  out << "\n";
  if (bad > 0) out << "skipped " << bad << " unreadable frame(s); first: " << first_bad << "\n";
  if (InterruptRequest::requested()) {
    err << "export-csv: interrupted after " << csv.rows() << " rows (" << seen << " of "
        << stats.message_count << " messages read); " << o.output << " holds those rows\n";
    return kExitInterrupted;
  }
  if (!r.ok()) {
    err << o.input << ": damaged recording, exported what was readable: " << r.first_error()
        << "\n";
    return 2;
  }
  return 0;
}

void add_export_csv_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<ExportCsvOptions>();
  CLI::App* cmd = app.add_subcommand(
      "export-csv",
      "Export a recording's fused frames (/frames) as CSV: t_s, t_ns, then per joint its "
      "rotation vector and angle (degrees), angular velocity (deg/s) and flags by name, and "
      "the ground truth beside them when the recording has it.\n"
      "Progress on stderr when it is a terminal.\n"
      "Exit codes: 0 written, 1 nothing written (bad arguments, no frames, unreadable input or "
      "output), 2 written from a damaged recording, 130 interrupted (Ctrl-C or SIGTERM; the "
      "rows so far are written).");
  cmd->add_option("FILE", opts->input, "MCAP recording with a /frames channel")->required();
  cmd->add_option("OUT", opts->output, "CSV file to write")->required();
  cmd->add_option("--joints", opts->joints,
                  "only these joints, in this order (comma-separated names as recorded, e.g. "
                  "right_forearm,right_wrist)")
      ->delimiter(',');
  cmd->callback([opts, &exit_code] {
    std::ostringstream out;
    // stderr directly: the progress bar must show while the export runs.
    exit_code = run_export_csv(*opts, out, std::cerr);
    std::fputs(out.str().c_str(), stdout);
  });
}

}  // namespace demtrack::daemon
