#include "daemon/status/status_json.hpp"

#include <array>
#include <cmath>
#include <concepts>
#include <limits>
#include <nlohmann/json.hpp>
#include <type_traits>
#include <vector>

namespace demtrack::daemon {

namespace {

// Writing keeps the keys in the order fields() lists them (ordered_json),
// so the document reads like the struct; reading looks keys up by name.
using Out = nlohmann::ordered_json;
using In = nlohmann::json;

// A status document is three levels deep; a far deeper one is not
// ours and is refused before it is built.
constexpr int kMaxDepth = 32;

constexpr const char* kSides[] = {"left", "right"};  // StationStatus::sides, as an object

template <typename T>
constexpr bool kIsRecord =
    std::is_same_v<T, DeviceStatus> || std::is_same_v<T, SideStatus> ||
    std::is_same_v<T, OutputStatus> || std::is_same_v<T, RecordingStatus> ||
    std::is_same_v<T, CalibrationStatusView> || std::is_same_v<T, CalibrationSegmentStatus>;

// S is T, or const T when writing.
template <typename S, typename T>
concept either = std::is_same_v<std::remove_const_t<S>, T>;

// Each struct's keys, once, in the document's order: to_json and
// parse_status_json both walk these, so the two cannot drift apart.
template <typename V, either<DeviceStatus> S>
void fields(V& v, S& d) {
  v("slot", d.slot);
  v("device_id", d.device_id);
  v("profile", d.profile);
  v("codec", d.codec);
  v("state", d.state);
  v("reason", d.reason);
  v("rate_hz", d.rate_hz);
  v("packets", d.packets);
  v("drops", d.drops);
  v("drops_queue_full", d.drops_queue_full);
  v("drops_transport", d.drops_transport);
  v("late_packets", d.late_packets);
  v("decode_errors", d.decode_errors);
  v("last_error", d.last_error);
  v("latency_ms", d.latency_ms);
}
template <typename V, either<SideStatus> S>
void fields(V& v, S& s) {
  v("joints_valid", s.joints_valid);
  v("joints_tracked", s.joints_tracked);
  v("joints_total", s.joints_total);
}
template <typename V, either<OutputStatus> S>
void fields(V& v, S& o) {
  v("name", o.name);
  v("frames", o.frames);
  v("dropped", o.dropped);
  v("stale", o.stale);
  v("errors", o.errors);
  v("last_error", o.last_error);
  v("receiver", o.receiver);
  v("refused", o.refused);
}
template <typename V, either<RecordingStatus> S>
void fields(V& v, S& r) {
  v("active", r.active);
  v("path", r.path);
  v("bytes", r.bytes);
  v("messages", r.messages);
  v("dropped", r.dropped);
  v("error", r.error);
}
template <typename V, either<CalibrationSegmentStatus> S>
void fields(V& v, S& c) {
  v("slot", c.slot);
  v("segment", c.segment);
  v("calibrated", c.calibrated);
  v("residual_deg", c.residual_deg);
  v("note", c.note);
}
template <typename V, either<CalibrationStatusView> S>
void fields(V& v, S& c) {
  v("state", c.state);
  v("step", c.step);
  v("progress", c.progress);
  v("step_number", c.step_number);
  v("steps", c.steps);
  v("pose", c.pose);
  v("step_remaining_s", c.step_remaining_s);
  v("messages", c.messages);
  v("segments", c.segments);
}
template <typename V, either<StationStatus> S>
void fields(V& v, S& s) {
  v("version", s.version);
  v("config_file", s.config_file);
  v("source", s.source);
  v("now_ns", s.now_ns);
  v("uptime_s", s.uptime_s);
  v("output_rate_hz", s.output_rate_hz);
  v("frames", s.frames);
  v("frame_rate_hz", s.frame_rate_hz);
  v("pipeline_latency_p50_us", s.pipeline_latency_p50_us);
  v("pipeline_latency_p99_us", s.pipeline_latency_p99_us);
  v("pipeline_state", s.pipeline_state);
  v("pipeline_stalled_s", s.pipeline_stalled_s);
  v("packet_queue_capacity", s.packet_queue_capacity);
  v("packet_queue_dropped", s.packet_queue_dropped);
  v("late_packets", s.late_packets);
  v("stale_frames", s.stale_frames);
  v("devices", s.devices);
  v("sides", s.sides);
  v("outputs", s.outputs);
  v("recording", s.recording);
  v("calibration", s.calibration);
}

// Builds one object from fields(): a struct member as a nested object, a
// vector of them as an array; everything else as nlohmann converts it.
class Writer {
 public:
  template <typename T>
  void operator()(const char* key, const T& v) {
    out_[key] = value(v);
  }
  template <typename T>
  static Out object(const T& v) {
    Writer w;
    fields(w, v);
    return std::move(w.out_);
  }

 private:
  template <typename T>
  static Out value(const T& v) {
    if constexpr (kIsRecord<T>) {
      return object(v);
    } else if constexpr (std::is_same_v<T, std::vector<DeviceStatus>> ||
                         std::is_same_v<T, std::vector<OutputStatus>> ||
                         std::is_same_v<T, std::vector<CalibrationSegmentStatus>>) {
      Out a = Out::array();
      for (const auto& item : v) a.push_back(object(item));
      return a;
    } else if constexpr (std::is_same_v<T, std::array<SideStatus, 2>>) {
      return {{kSides[0], object(v[0])}, {kSides[1], object(v[1])}};
    } else {
      return v;  // strings, numbers (a non-finite double dumps as null), bools, string lists
    }
  }

  Out out_ = Out::object();
};

// Reads the members fields() lists from one object: a missing key keeps
// the default, a wrong type records the first error with the key's path.
class Reader {
 public:
  Reader(const In& o, std::string path, std::string& error)
      : o_(o), path_(std::move(path)), error_(error) {}

  template <typename T>
  void operator()(const char* key, T& out) {
    const auto it = o_.find(key);
    if (it != o_.end()) read(*it, path_.empty() ? key : path_ + "." + key, out);
  }

 private:
  void read(const In& v, const std::string& at, std::string& out) {
    if (v.is_string())
      out = v.get<std::string>();
    else
      bad(at, "a string");
  }
  // null stands for a non-finite number (to_json writes NaN and ±inf so).
  void read(const In& v, const std::string& at, double& out) {
    if (v.is_number())
      out = v.get<double>();
    else if (v.is_null())
      out = std::nan("");
    else
      bad(at, "a number");
  }
  void read(const In& v, const std::string& at, bool& out) {
    if (v.is_boolean())
      out = v.get<bool>();
    else
      bad(at, "true or false");
  }
  // now_ns: our writer writes an integer, read exactly.
  void read(const In& v, const std::string& at, std::int64_t& out) {
    constexpr std::uint64_t max = std::numeric_limits<std::int64_t>::max();
    if (v.is_number_integer() && (!v.is_number_unsigned() || v.get<std::uint64_t>() <= max))
      out = v.get<std::int64_t>();
    else
      bad(at, "a whole number of nanoseconds");
  }
  // Counts. Our writer writes integers; a whole float (7.0, 1e3) counts too.
  template <std::unsigned_integral T>
  requires(!std::is_same_v<T, bool>) void read(const In& v, const std::string& at, T& out) {
    const double d = v.is_number_float() ? v.get<double>() : -1;
    std::uint64_t n = 0;
    if (v.is_number_unsigned())
      n = v.get<std::uint64_t>();
    else if (d >= 0 && d == std::floor(d) && d < 0x1p64)
      n = static_cast<std::uint64_t>(d);
    else
      return bad(at, "a whole number ≥ 0");
    constexpr std::uint64_t max = std::numeric_limits<T>::max();
    if (n > max) return bad(at, "a whole number ≤ " + std::to_string(max));
    out = static_cast<T>(n);
  }
  // Calibration messages: ones that are not strings are skipped, not an error.
  void read(const In& v, const std::string& at, std::vector<std::string>& out) {
    if (!v.is_array()) return bad(at, "an array");
    for (const auto& m : v)
      if (m.is_string()) out.push_back(m.get<std::string>());
  }
  template <typename T>
  requires kIsRecord<T>
  void read(const In& v, const std::string& at, T& out) {
    if (!v.is_object()) return bad(at, "an object");
    Reader r(v, at, error_);
    fields(r, out);
  }
  // Stops at the first element that is not an object.
  template <typename T>
  requires kIsRecord<T>
  void read(const In& v, const std::string& at, std::vector<T>& out) {
    if (!v.is_array()) return bad(at, "an array");
    for (std::size_t i = 0; i < v.size() && error_.empty(); ++i)
      read(v[i], at + "[" + std::to_string(i) + "]", out.emplace_back());
  }
  void read(const In& v, const std::string& at, std::array<SideStatus, 2>& out) {
    if (!v.is_object()) return bad(at, "an object");
    Reader r(v, at, error_);
    for (std::size_t k = 0; k < out.size(); ++k) r(kSides[k], out[k]);
  }
  void bad(const std::string& at, const std::string& what) {
    if (error_.empty()) error_ = "status '" + at + "': expected " + what;
  }

  const In& o_;
  std::string path_;
  std::string& error_;
};

// nlohmann's parse_error text without its "[json.exception.parse_error.N]
// parse error at line L, column C: " prefix: the byte offset says where.
std::string parse_error_text(const In::parse_error& e) {
  const std::string what = e.what();
  const auto at = what.find("column ");
  const auto colon = at == std::string::npos ? at : what.find(": ", at);
  return colon == std::string::npos ? what : what.substr(colon + 2);
}

}  // namespace

std::string to_json(const StationStatus& s) {
  // Invalid UTF-8 (device text) is written as U+FFFD.
  return Writer::object(s).dump(-1, ' ', false, Out::error_handler_t::replace);
}

std::optional<StationStatus> parse_status_json(std::string_view text, std::string& error) {
  error.clear();
  bool too_deep = false;
  const auto limit_depth = [&](int depth, In::parse_event_t, In&) {
    too_deep = too_deep || depth > kMaxDepth;
    return !too_deep;
  };
  In root;
  try {
    root = In::parse(text, limit_depth);
  } catch (const In::parse_error& e) {
    error =
        "JSON at byte " + std::to_string(e.byte > 0 ? e.byte - 1 : 0) + ": " + parse_error_text(e);
    return std::nullopt;
  }
  if (too_deep) {
    error = "JSON: nested too deeply (more than " + std::to_string(kMaxDepth) + " levels)";
    return std::nullopt;
  }
  if (!root.is_object()) {
    error = "status: expected a JSON object";
    return std::nullopt;
  }
  StationStatus s;
  Reader r(root, "", error);
  fields(r, s);
  if (!error.empty()) return std::nullopt;
  return s;
}

}  // namespace demtrack::daemon
