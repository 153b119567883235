#include "daemon/status/status_view.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace demtrack::daemon {

namespace {

// Control characters (C0, DEL) would let a device string move the cursor.
std::string sanitize(const std::string& s) {
  std::string out = s;
  for (char& c : out) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7F) c = '?';
  }
  return out;
}

// Cuts to `width` code points (continuation bytes do not count).
std::string fit(const std::string& s, std::size_t width) {
  std::size_t points = 0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if ((static_cast<unsigned char>(s[i]) & 0xC0) == 0x80) continue;
    if (points == width) return s.substr(0, i);
    ++points;
  }
  return s;
}

std::string printf_string(const char* fmt, auto... args) {
  char buf[256];
  std::snprintf(buf, sizeof buf, fmt, args...);
  return buf;
}

// Finite or a dash, so a NaN never reaches the screen.
std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  return printf_string("%.*f", decimals, v);
}

std::string side_line(const char* name, const SideStatus& s) {
  return printf_string("%s %u/%u valid, %u tracked", name, s.joints_valid, s.joints_total,
                       s.joints_tracked);
}

// Code points of a UTF-8 string.
std::size_t columns(const std::string& s) {
  std::size_t n = 0;
  for (const char c : s) n += (static_cast<unsigned char>(c) & 0xC0) != 0x80 ? 1 : 0;
  return n;
}

// Word-wrapped to `width` columns, every line after the first indented by
// `indent` spaces; a word longer than a line is cut.
std::vector<std::string> wrap(const std::string& text, std::size_t width, std::size_t indent) {
  std::vector<std::string> out;
  std::string line;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t end = std::min(text.find(' ', pos), text.size());
    const std::string word = text.substr(pos, end - pos);
    pos = end + 1;
    if (word.empty()) continue;

    if (!line.empty() && columns(line) + 1 + columns(word) > width) {
      out.push_back(line);
      line.clear();
    }
    if (line.empty()) {
      line.assign(out.empty() ? 0 : indent, ' ');
    } else {
      line += ' ';
    }
    line += word;
  }
  if (!line.empty()) out.push_back(line);
  for (auto& l : out) l = fit(l, width);
  return out;
}

}  // namespace

std::string format_duration(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) seconds = 0;
  const auto total = static_cast<std::uint64_t>(seconds);
  const auto h = total / 3600, m = total / 60 % 60, s = total % 60;
  if (h > 0)
    return printf_string("%lluh%02llum%02llus", static_cast<unsigned long long>(h),
                         static_cast<unsigned long long>(m), static_cast<unsigned long long>(s));
  if (m > 0)
    return printf_string("%llum%02llus", static_cast<unsigned long long>(m),
                         static_cast<unsigned long long>(s));
  return printf_string("%llus", static_cast<unsigned long long>(s));
}

std::string format_bytes(std::uint64_t bytes) {
  if (bytes < 1000) return std::to_string(bytes) + " B";
  const char* units[] = {"kB", "MB", "GB", "TB"};
  double v = static_cast<double>(bytes) / 1000;
  std::size_t u = 0;
  while (v >= 1000 && u + 1 < std::size(units)) {
    v /= 1000;
    ++u;
  }
  return printf_string("%.1f %s", v, units[u]);
}

std::vector<std::string> render_status(const StationStatus& st, std::size_t width,
                                       std::size_t height) {
  width = std::max<std::size_t>(width, 40);
  std::vector<std::string> lines;
  const auto add = [&](const std::string& s) { lines.push_back(fit(sanitize(s), width)); };

  add("demtrackd " + (st.version.empty() ? std::string("?") : st.version) + "  " +
      (st.source.empty() ? std::string("?") : st.source) + "  up " + format_duration(st.uptime_s) +
      (st.config_file.empty() ? "" : "  " + st.config_file));
  add("frames " + std::to_string(st.frames) + " @ " + fixed(st.frame_rate_hz, 1) + "/" +
      fixed(st.output_rate_hz, 0) + " Hz  latency p50 " + fixed(st.pipeline_latency_p50_us, 0) +
      " us  p99 " + fixed(st.pipeline_latency_p99_us, 0) + " us");
  if (st.pipeline_state != "running" && !st.pipeline_state.empty()) {
    add("! pipeline " + st.pipeline_state + " " + fixed(st.pipeline_stalled_s, 1) + " s");
  }
  // Every loss with its reason, once there is one.
  if (st.packet_queue_dropped + st.late_packets + st.stale_frames > 0) {
    add("dropped: " + std::to_string(st.packet_queue_dropped) + " packets queue full (of " +
        std::to_string(st.packet_queue_capacity) + "), " + std::to_string(st.late_packets) +
        " late, " + std::to_string(st.stale_frames) + " stale frames");
  }

  if (st.devices.empty()) {
    add("devices: none configured");
  } else {
    add(printf_string("%-22s %-10s %8s %7s %7s %7s", "DEVICE", "STATE", "RATE Hz", "DROPS",
                      "ERRORS", "LAT ms"));
    for (const auto& d : st.devices) {
      add(printf_string("%-22s %-10s %8s %7llu %7llu %7s", fit(sanitize(d.slot), 22).c_str(),
                        fit(sanitize(d.state), 10).c_str(), fixed(d.rate_hz, 1).c_str(),
                        static_cast<unsigned long long>(d.drops),
                        static_cast<unsigned long long>(d.decode_errors),
                        fixed(d.latency_ms, 1).c_str()));
      // The why matters more than the id when something is wrong.
      if (!d.last_error.empty()) {
        add("  ! " + d.last_error);
      } else if (!d.reason.empty()) {
        add("  " + d.reason);
      }
    }
  }
  add("joints  " + side_line("left", st.sides[0]) + "  |  " + side_line("right", st.sides[1]));

  if (st.outputs.empty()) {
    add("outputs: none");
  } else {
    for (const auto& o : st.outputs) {
      add("output " + o.name + "  frames " + std::to_string(o.frames) + "  dropped " +
          std::to_string(o.dropped) + "  stale " + std::to_string(o.stale) + "  errors " +
          std::to_string(o.errors));
      // A receiver that is not started yet is a state, not an error.
      if (!o.receiver.empty()) add("  receiver " + o.receiver + " (frames go out once it runs)");
      if (!o.last_error.empty()) add("  ! " + o.last_error);
    }
  }

  const auto& r = st.recording;
  if (r.active) {
    // Figures first: a long path is what gets cut at the edge.
    add("recording " + format_bytes(r.bytes) + "  " + std::to_string(r.messages) + " msgs  " +
        std::to_string(r.dropped) + " dropped  " + r.path);
  } else {
    add(r.error.empty() ? "recording off" : "recording stopped: " + r.error);
  }

  const auto& c = st.calibration;
  std::string cal = "calibration " + c.state;
  if (c.state == "running") {
    const double pct = std::isfinite(c.progress) ? std::clamp(c.progress, 0.0, 1.0) * 100 : 0;
    if (c.steps > 0) {
      cal += " step " + std::to_string(c.step_number) + "/" + std::to_string(c.steps);
    }
    cal += " " + fixed(pct, 0) + "%  " + sanitize(c.step);
  }
  // The instruction is what the wearer reads: wrapped at words, never cut.
  for (const auto& l : wrap(cal, width, 2)) lines.push_back(l);
  for (const auto& m : c.messages) {
    for (const auto& l : wrap("  " + sanitize(m), width, 4)) lines.push_back(l);
  }
  return fit_height(std::move(lines), height);
}

std::vector<std::string> fit_height(std::vector<std::string> lines, std::size_t height) {
  if (height == 0 || lines.size() <= height) return lines;
  height = std::max<std::size_t>(height, 2);
  // The devices' reason lines go first (the header, the figures and the
  // calibration instruction stay), then the end is cut with a pointer.
  std::vector<std::string> kept;
  std::size_t extra = lines.size() - height;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const bool device_detail = i > 2 && lines[i].starts_with("  ") && i + 1 < lines.size() &&
                               !lines[i - 1].starts_with("output ") &&
                               !lines[i - 1].starts_with("calibration");
    if (extra > 0 && device_detail && !lines[i].starts_with("  !")) {
      --extra;
      continue;
    }
    kept.push_back(std::move(lines[i]));
  }
  if (kept.size() <= height) return kept;
  const std::size_t hidden = kept.size() - (height - 1);
  kept.resize(height - 1);
  kept.push_back("... " + std::to_string(hidden) +
                 " more lines (a taller terminal, or `demtrack status`)");
  return kept;
}

std::string status_summary(const StationStatus& st) {
  std::size_t streaming = 0;
  for (const auto& d : st.devices) {
    if (d.state == "streaming" || d.state == "simulated" || d.state == "replay") ++streaming;
  }
  std::string s;
  if (st.pipeline_state != "running" && !st.pipeline_state.empty()) {
    s = "pipeline " + st.pipeline_state + " " + fixed(st.pipeline_stalled_s, 1) + " s; ";
  }
  s += std::to_string(st.frames) + " frames at " + fixed(st.frame_rate_hz, 1) + " Hz, " +
       std::to_string(streaming) + "/" + std::to_string(st.devices.size()) +
       " devices streaming, dropped " + std::to_string(st.packet_queue_dropped) + " packets, " +
       std::to_string(st.stale_frames) + " stale frames";
  return sanitize(s);
}

}  // namespace demtrack::daemon
