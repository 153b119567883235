#include "daemon/status/status_json.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace demtrack::daemon {

namespace {

// Length of the valid UTF-8 sequence starting at s[i], 0 if invalid.
std::size_t utf8_length(std::string_view s, std::size_t i) {
  const auto b = static_cast<unsigned char>(s[i]);
  std::size_t n = 0;
  std::uint32_t cp = 0;
  if (b < 0x80) return 1;
  if ((b & 0xE0) == 0xC0) {
    n = 2;
    cp = b & 0x1F;
  } else if ((b & 0xF0) == 0xE0) {
    n = 3;
    cp = b & 0x0F;
  } else if ((b & 0xF8) == 0xF0) {
    n = 4;
    cp = b & 0x07;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (std::size_t k = 1; k < n; ++k) {
    const auto c = static_cast<unsigned char>(s[i + k]);
    if ((c & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (c & 0x3F);
  }
  // Overlong forms, surrogates and beyond U+10FFFF are invalid.
  const std::uint32_t min[] = {0, 0, 0x80, 0x800, 0x10000};
  if (cp < min[n] || cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) return 0;
  return n;
}

// Builds one JSON object; keys are written in call order.
class Object {
 public:
  Object& raw(std::string_view key, const std::string& value) {
    out_ += first_ ? "" : ",";
    first_ = false;
    out_ += json_string(key);
    out_ += ':';
    out_ += value;
    return *this;
  }
  Object& str(std::string_view key, std::string_view v) { return raw(key, json_string(v)); }
  Object& num(std::string_view key, double v) { return raw(key, json_number(v)); }
  Object& uint(std::string_view key, std::uint64_t v) { return raw(key, std::to_string(v)); }
  Object& sint(std::string_view key, std::int64_t v) { return raw(key, std::to_string(v)); }
  Object& boolean(std::string_view key, bool v) { return raw(key, v ? "true" : "false"); }
  std::string done() { return out_ + "}"; }

 private:
  std::string out_ = "{";
  bool first_ = true;
};

template <typename T, typename F>
std::string array(const std::vector<T>& items, F&& item) {
  std::string out = "[";
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? "," : "") + item(items[i]);
  return out + "]";
}

std::string device_json(const DeviceStatus& d) {
  return Object()
      .str("slot", d.slot)
      .str("device_id", d.device_id)
      .str("profile", d.profile)
      .str("codec", d.codec)
      .str("state", d.state)
      .str("reason", d.reason)
      .num("rate_hz", d.rate_hz)
      .uint("packets", d.packets)
      .uint("drops", d.drops)
      .uint("decode_errors", d.decode_errors)
      .str("last_error", d.last_error)
      .num("latency_ms", d.latency_ms)
      .done();
}

std::string side_json(const SideStatus& s) {
  return Object()
      .uint("joints_valid", s.joints_valid)
      .uint("joints_tracked", s.joints_tracked)
      .uint("joints_total", s.joints_total)
      .done();
}

std::string output_json(const OutputStatus& o) {
  return Object()
      .str("name", o.name)
      .uint("frames", o.frames)
      .uint("dropped", o.dropped)
      .uint("errors", o.errors)
      .str("last_error", o.last_error)
      .done();
}

}  // namespace

std::string json_string(std::string_view s) {
  std::string out = "\"";
  static const char* kHex = "0123456789abcdef";
  for (std::size_t i = 0; i < s.size();) {
    const char c = s[i];
    const auto u = static_cast<unsigned char>(c);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (c == '\n') {
      out += "\\n";
    } else if (c == '\r') {
      out += "\\r";
    } else if (c == '\t') {
      out += "\\t";
    } else if (u < 0x20 || u == 0x7F) {
      out += "\\u00";
      out += kHex[u >> 4];
      out += kHex[u & 0xF];
    } else if (u >= 0x80) {
      const std::size_t n = utf8_length(s, i);
      if (n == 0) {
        out += "\\ufffd";
        ++i;
        continue;
      }
      out.append(s.substr(i, n));
      i += n;
      continue;
    } else {
      out += c;
    }
    ++i;
  }
  return out + "\"";
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string to_json(const StationStatus& s) {
  const auto& c = s.calibration;
  const std::string calibration =
      Object()
          .str("state", c.state)
          .str("step", c.step)
          .num("progress", c.progress)
          .raw("messages", array(c.messages, [](const std::string& m) { return json_string(m); }))
          .done();
  const auto& r = s.recording;
  const std::string recording = Object()
                                    .boolean("active", r.active)
                                    .str("path", r.path)
                                    .uint("bytes", r.bytes)
                                    .uint("messages", r.messages)
                                    .uint("dropped", r.dropped)
                                    .str("error", r.error)
                                    .done();
  const std::string sides =
      Object().raw("left", side_json(s.sides[0])).raw("right", side_json(s.sides[1])).done();
  return Object()
      .str("version", s.version)
      .str("config_file", s.config_file)
      .str("source", s.source)
      .sint("now_ns", s.now_ns)
      .num("uptime_s", s.uptime_s)
      .num("output_rate_hz", s.output_rate_hz)
      .uint("frames", s.frames)
      .num("frame_rate_hz", s.frame_rate_hz)
      .num("pipeline_latency_p50_us", s.pipeline_latency_p50_us)
      .num("pipeline_latency_p99_us", s.pipeline_latency_p99_us)
      .raw("devices", array(s.devices, device_json))
      .raw("sides", sides)
      .raw("outputs", array(s.outputs, output_json))
      .raw("recording", recording)
      .raw("calibration", calibration)
      .done();
}

}  // namespace demtrack::daemon
