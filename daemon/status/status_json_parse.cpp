// Reading the status document back (for `demtrack status` and tests): a
// small strict JSON reader (RFC 8259) into a value tree, then the
// StationStatus fields by name. Unknown keys are ignored so a newer
// daemon's status still renders; a wrong type for a known key is an error.
#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <variant>

#include "daemon/status/status_json.hpp"

namespace demtrack::daemon {

namespace {

struct Value;
using Object = std::map<std::string, Value, std::less<>>;
using Array = std::vector<Value>;
struct Value {
  std::variant<std::nullptr_t, bool, double, std::string, std::shared_ptr<Array>,
               std::shared_ptr<Object>>
      v;
};

class Reader {
 public:
  explicit Reader(std::string_view s) : s_(s) {}

  bool document(Value& out) {
    if (!value(out, 0)) return false;
    skip();
    if (i_ != s_.size()) return fail("unexpected text after the document");
    return true;
  }
  const std::string& error() const { return error_; }

 private:
  bool fail(const std::string& what) {
    if (error_.empty()) error_ = "JSON at byte " + std::to_string(i_) + ": " + what;
    return false;
  }
  void skip() {
    while (i_ < s_.size() && (s_[i_] == ' ' || s_[i_] == '\n' || s_[i_] == '\r' || s_[i_] == '\t'))
      ++i_;
  }
  bool literal(std::string_view word) {
    if (s_.substr(i_, word.size()) != word) return fail("invalid literal");
    i_ += word.size();
    return true;
  }
  bool value(Value& out, int depth) {
    if (depth > 32) return fail("nested too deeply");
    skip();
    if (i_ >= s_.size()) return fail("unexpected end");
    const char c = s_[i_];
    if (c == '{') return object(out, depth);
    if (c == '[') return array(out, depth);
    if (c == '"') {
      std::string s;
      if (!string(s)) return false;
      out.v = std::move(s);
      return true;
    }
    if (c == 't') return literal("true") && (out.v = true, true);
    if (c == 'f') return literal("false") && (out.v = false, true);
    if (c == 'n') return literal("null") && (out.v = nullptr, true);
    return number(out);
  }
  bool number(Value& out) {
    const std::size_t start = i_;
    if (i_ < s_.size() && s_[i_] == '-') ++i_;
    const auto digits = [&] {
      const std::size_t b = i_;
      while (i_ < s_.size() && s_[i_] >= '0' && s_[i_] <= '9') ++i_;
      return i_ > b;
    };
    if (!digits()) return fail("expected a value");
    if (i_ < s_.size() && s_[i_] == '.') {
      ++i_;
      if (!digits()) return fail("expected digits after '.'");
    }
    if (i_ < s_.size() && (s_[i_] == 'e' || s_[i_] == 'E')) {
      ++i_;
      if (i_ < s_.size() && (s_[i_] == '+' || s_[i_] == '-')) ++i_;
      if (!digits()) return fail("expected an exponent");
    }
    const std::string text(s_.substr(start, i_ - start));
    out.v = std::strtod(text.c_str(), nullptr);
    return true;
  }
  static void utf8(std::string& out, std::uint32_t cp) {
    if (cp < 0x80) {
      out += static_cast<char>(cp);
    } else if (cp < 0x800) {
      out += static_cast<char>(0xC0 | (cp >> 6));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += static_cast<char>(0xE0 | (cp >> 12));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
      out += static_cast<char>(0xF0 | (cp >> 18));
      out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
      out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
      out += static_cast<char>(0x80 | (cp & 0x3F));
    }
  }
  bool hex4(std::uint32_t& cp) {
    if (i_ + 4 > s_.size()) return fail("truncated \\u escape");
    cp = 0;
    for (int k = 0; k < 4; ++k) {
      const char h = s_[i_++];
      cp <<= 4;
      if (h >= '0' && h <= '9')
        cp |= static_cast<std::uint32_t>(h - '0');
      else if (h >= 'a' && h <= 'f')
        cp |= static_cast<std::uint32_t>(h - 'a' + 10);
      else if (h >= 'A' && h <= 'F')
        cp |= static_cast<std::uint32_t>(h - 'A' + 10);
      else
        return fail("bad \\u escape");
    }
    return true;
  }
  bool string(std::string& out) {
    ++i_;  // opening quote
    while (i_ < s_.size()) {
      const char c = s_[i_++];
      if (c == '"') return true;
      if (static_cast<unsigned char>(c) < 0x20) return fail("control character in a string");
      if (c != '\\') {
        out += c;
        continue;
      }
      if (i_ >= s_.size()) break;
      const char e = s_[i_++];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          std::uint32_t cp = 0;
          if (!hex4(cp)) return false;
          if (cp >= 0xD800 && cp < 0xDC00 && s_.substr(i_, 2) == "\\u") {
            i_ += 2;
            std::uint32_t lo = 0;
            if (!hex4(lo)) return false;
            cp = (lo >= 0xDC00 && lo < 0xE000) ? 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00)
                                               : 0xFFFD;
          } else if (cp >= 0xD800 && cp < 0xE000) {
            cp = 0xFFFD;  // a lone surrogate
          }
          utf8(out, cp);
          break;
        }
        default: return fail("bad escape");
      }
    }
    return fail("unterminated string");
  }
  bool array(Value& out, int depth) {
    ++i_;
    auto a = std::make_shared<Array>();
    skip();
    if (i_ < s_.size() && s_[i_] == ']') {
      ++i_;
      out.v = a;
      return true;
    }
    for (;;) {
      Value v;
      if (!value(v, depth + 1)) return false;
      a->push_back(std::move(v));
      skip();
      if (i_ < s_.size() && s_[i_] == ',') {
        ++i_;
        continue;
      }
      if (i_ < s_.size() && s_[i_] == ']') {
        ++i_;
        out.v = a;
        return true;
      }
      return fail("expected ',' or ']'");
    }
  }
  bool object(Value& out, int depth) {
    ++i_;
    auto o = std::make_shared<Object>();
    skip();
    if (i_ < s_.size() && s_[i_] == '}') {
      ++i_;
      out.v = o;
      return true;
    }
    for (;;) {
      skip();
      if (i_ >= s_.size() || s_[i_] != '"') return fail("expected a key");
      std::string key;
      if (!string(key)) return false;
      skip();
      if (i_ >= s_.size() || s_[i_] != ':') return fail("expected ':'");
      ++i_;
      Value v;
      if (!value(v, depth + 1)) return false;
      (*o)[key] = std::move(v);
      skip();
      if (i_ < s_.size() && s_[i_] == ',') {
        ++i_;
        continue;
      }
      if (i_ < s_.size() && s_[i_] == '}') {
        ++i_;
        out.v = o;
        return true;
      }
      return fail("expected ',' or '}'");
    }
  }

  std::string_view s_;
  std::size_t i_ = 0;
  std::string error_;
};

// Field access by name; records the first type error.
class Fields {
 public:
  Fields(const Object& o, std::string path, std::string& error)
      : o_(o), path_(std::move(path)), error_(error) {}

  void str(std::string_view key, std::string& out) {
    if (const Value* v = find(key)) {
      if (const auto* s = std::get_if<std::string>(&v->v))
        out = *s;
      else
        bad(key, "a string");
    }
  }
  // null stands for a non-finite number (see to_json).
  void num(std::string_view key, double& out) {
    if (const Value* v = find(key)) {
      if (const auto* d = std::get_if<double>(&v->v))
        out = *d;
      else if (std::holds_alternative<std::nullptr_t>(v->v))
        out = std::nan("");
      else
        bad(key, "a number");
    }
  }
  template <typename T>
  void count(std::string_view key, T& out) {
    double d = 0;
    if (const Value* v = find(key)) {
      const auto* p = std::get_if<double>(&v->v);
      if (p == nullptr || *p < 0 || *p != std::floor(*p)) return bad(key, "a whole number ≥ 0");
      d = *p;
      out = static_cast<T>(d);
    }
  }
  void boolean(std::string_view key, bool& out) {
    if (const Value* v = find(key)) {
      if (const auto* b = std::get_if<bool>(&v->v))
        out = *b;
      else
        bad(key, "true or false");
    }
  }
  const Object* object(std::string_view key) {
    if (const Value* v = find(key)) {
      if (const auto* o = std::get_if<std::shared_ptr<Object>>(&v->v)) return o->get();
      bad(key, "an object");
    }
    return nullptr;
  }
  const Array* array(std::string_view key) {
    if (const Value* v = find(key)) {
      if (const auto* a = std::get_if<std::shared_ptr<Array>>(&v->v)) return a->get();
      bad(key, "an array");
    }
    return nullptr;
  }
  std::string path(std::string_view key) const {
    return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
  }

 private:
  const Value* find(std::string_view key) const {
    const auto it = o_.find(key);
    return it == o_.end() ? nullptr : &it->second;
  }
  void bad(std::string_view key, std::string_view what) {
    if (error_.empty()) error_ = "status '" + path(key) + "': expected " + std::string(what);
  }

  const Object& o_;
  std::string path_;
  std::string& error_;
};

const Object* as_object(const Value& v) {
  const auto* o = std::get_if<std::shared_ptr<Object>>(&v.v);
  return o ? o->get() : nullptr;
}

}  // namespace

std::optional<StationStatus> parse_status_json(std::string_view text, std::string& error) {
  error.clear();
  Value root;
  Reader reader(text);
  if (!reader.document(root)) {
    error = reader.error();
    return std::nullopt;
  }
  const Object* top = as_object(root);
  if (top == nullptr) {
    error = "status: expected a JSON object";
    return std::nullopt;
  }
  StationStatus s;
  Fields f(*top, "", error);
  f.str("version", s.version);
  f.str("config_file", s.config_file);
  f.str("source", s.source);
  double now = 0;
  f.num("now_ns", now);
  s.now_ns = std::isfinite(now) ? static_cast<std::int64_t>(now) : 0;
  f.num("uptime_s", s.uptime_s);
  f.num("output_rate_hz", s.output_rate_hz);
  f.count("frames", s.frames);
  f.num("frame_rate_hz", s.frame_rate_hz);
  f.num("pipeline_latency_p50_us", s.pipeline_latency_p50_us);
  f.num("pipeline_latency_p99_us", s.pipeline_latency_p99_us);
  if (const Array* devices = f.array("devices")) {
    for (std::size_t i = 0; i < devices->size(); ++i) {
      const Object* o = as_object((*devices)[i]);
      const std::string path = "devices[" + std::to_string(i) + "]";
      if (o == nullptr) {
        if (error.empty()) error = "status '" + path + "': expected an object";
        break;
      }
      DeviceStatus d;
      Fields g(*o, path, error);
      g.str("slot", d.slot);
      g.str("device_id", d.device_id);
      g.str("profile", d.profile);
      g.str("codec", d.codec);
      g.str("state", d.state);
      g.str("reason", d.reason);
      g.num("rate_hz", d.rate_hz);
      g.count("packets", d.packets);
      g.count("drops", d.drops);
      g.count("decode_errors", d.decode_errors);
      g.str("last_error", d.last_error);
      g.num("latency_ms", d.latency_ms);
      s.devices.push_back(std::move(d));
    }
  }
  if (const Object* sides = f.object("sides")) {
    Fields g(*sides, "sides", error);
    const char* names[] = {"left", "right"};
    for (std::size_t k = 0; k < 2; ++k) {
      if (const Object* side = g.object(names[k])) {
        Fields h(*side, g.path(names[k]), error);
        h.count("joints_valid", s.sides[k].joints_valid);
        h.count("joints_tracked", s.sides[k].joints_tracked);
        h.count("joints_total", s.sides[k].joints_total);
      }
    }
  }
  if (const Array* outputs = f.array("outputs")) {
    for (std::size_t i = 0; i < outputs->size(); ++i) {
      const Object* o = as_object((*outputs)[i]);
      const std::string path = "outputs[" + std::to_string(i) + "]";
      if (o == nullptr) {
        if (error.empty()) error = "status '" + path + "': expected an object";
        break;
      }
      OutputStatus out;
      Fields g(*o, path, error);
      g.str("name", out.name);
      g.count("frames", out.frames);
      g.count("dropped", out.dropped);
      g.count("errors", out.errors);
      g.str("last_error", out.last_error);
      s.outputs.push_back(std::move(out));
    }
  }
  if (const Object* r = f.object("recording")) {
    Fields g(*r, "recording", error);
    g.boolean("active", s.recording.active);
    g.str("path", s.recording.path);
    g.count("bytes", s.recording.bytes);
    g.count("messages", s.recording.messages);
    g.count("dropped", s.recording.dropped);
    g.str("error", s.recording.error);
  }
  if (const Object* c = f.object("calibration")) {
    Fields g(*c, "calibration", error);
    g.str("state", s.calibration.state);
    g.str("step", s.calibration.step);
    g.num("progress", s.calibration.progress);
    if (const Array* m = g.array("messages")) {
      for (const auto& v : *m) {
        if (const auto* str = std::get_if<std::string>(&v.v))
          s.calibration.messages.push_back(*str);
      }
    }
  }
  if (!error.empty()) return std::nullopt;
  return s;
}

}  // namespace demtrack::daemon
