#include "sim/recording/recorded_pipeline.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <system_error>

#include "devices/text_file.hpp"

namespace demtrack::sim {

namespace {

constexpr std::string_view kStart = "start ";

std::string number(double v) {
  std::array<char, 32> buf{};
  const auto r = std::to_chars(buf.data(), buf.data() + buf.size(), v);
  return std::string(buf.data(), r.ptr);
}

std::string slot_key(std::size_t i, std::string_view field) {
  return "slot." + std::to_string(i) + "." + std::string(field);
}

// Parsing helpers over the metadata map; each failure names the key.
class Fields {
 public:
  Fields(const mcap::StringMap& m, std::string& error) : m_(m), error_(error) {}

  const std::string* get(const std::string& key, bool required = true) {
    const auto it = m_.find(key);
    if (it == m_.end()) {
      if (required) fail("missing key '" + key + "'");
      return nullptr;
    }
    return &it->second;
  }
  template <typename Int>
  std::optional<Int> integer(const std::string& key) {
    const std::string* s = get(key);
    if (!s) return std::nullopt;
    Int v{};
    const auto r = std::from_chars(s->data(), s->data() + s->size(), v);
    if (r.ec != std::errc{} || r.ptr != s->data() + s->size()) {
      fail("key '" + key + "': expected an integer, got '" + *s + "'");
      return std::nullopt;
    }
    return v;
  }
  std::optional<double> real(const std::string& key, bool required = true) {
    const std::string* s = get(key, required);
    if (!s) return std::nullopt;
    double v = 0;
    const auto r = std::from_chars(s->data(), s->data() + s->size(), v);
    if (r.ec != std::errc{} || r.ptr != s->data() + s->size() || !std::isfinite(v)) {
      fail("key '" + key + "': expected a finite number, got '" + *s + "'");
      return std::nullopt;
    }
    return v;
  }
  bool ok() const { return error_.empty(); }
  void fail(std::string message) {
    if (error_.empty()) error_ = std::string(kPipelineMetadata) + ": " + std::move(message);
  }

 private:
  const mcap::StringMap& m_;
  std::string& error_;
};

const mcap::Attachment* find_attachment(const mcap::Reader& reader, const std::string& name) {
  const mcap::Attachment* found = nullptr;
  for (const auto& a : reader.attachments()) {
    if (a.attachment.name == name) found = &a.attachment;  // the newest wins
  }
  return found;
}

}  // namespace

std::optional<std::string> calibration_event_message(const fusion::CalibrationPlan& plan) {
  if (plan.name.empty() || !fusion::CalibrationPlan::named(plan.name)) return std::nullopt;
  return std::string(kStart) + plan.name;
}

std::optional<fusion::CalibrationPlan> parse_calibration_event(std::string_view message,
                                                               std::string& error) {
  if (message.starts_with(kStart)) {
    if (auto plan = fusion::CalibrationPlan::named(message.substr(kStart.size()))) return plan;
  }
  std::string known;
  for (const std::string_view n : fusion::CalibrationPlan::base_names())
    known += std::string(known.empty() ? "" : ", ") + "'start " + std::string(n) + "[+functional]'";
  error = "calibration event '" + std::string(message) + "': expected one of " + known;
  return std::nullopt;
}

std::optional<fusion::CalibrationPlan> calibration_event_plan(std::string_view message_encoding,
                                                              std::span<const std::uint8_t> event,
                                                              std::string& error) {
  error.clear();
  std::string why;
  const auto e = mcap::decode_event(message_encoding, event, why);
  if (!e || e->source != kCalibrationEventSource) return std::nullopt;
  return parse_calibration_event(e->message, error);
}

std::string axis_map_text(const AxisMap& axes) {
  static constexpr std::array<char, 3> kAxis = {'x', 'y', 'z'};
  std::string s;
  for (std::size_t i = 0; i < 3; ++i) {
    if (i) s += ", ";
    s += kAxis[i];
    s += '=';
    if (axes.sign[i] < 0) s += '-';
    s += kAxis[axes.source[i] % 3];
  }
  return s;
}

bool record_pipeline(mcap::Recorder& recorder, const PipelineConfig& config,
                     const std::map<std::string, std::string>& attached,
                     const std::map<std::string, std::string>& profile_texts, std::int64_t t_ns,
                     std::string& error) {
  mcap::StringMap m;
  m["version"] = "1";
  m["output_period_ns"] = std::to_string(config.output_period_ns);
  m["output_delay_ns"] = std::to_string(config.output_delay_ns);
  m["joint_limits"] = config.joint_limits ? "true" : "false";
  m["joint_heading"] = config.joint_heading ? "true" : "false";
  m["degrade.hold_ns"] = std::to_string(config.degrade.hold_ns);
  m["degrade.decay_ns"] = std::to_string(config.degrade.decay_ns);
  const auto& b = config.body;
  m["body.height"] = number(b.height);
  const auto opt = [&](const char* key, const std::optional<double>& v) {
    if (v) m[key] = number(*v);
  };
  opt("body.shoulder_width", b.shoulder_width);
  opt("body.upper_arm", b.upper_arm);
  opt("body.forearm", b.forearm);
  opt("body.hand_length", b.hand_length);
  opt("body.hand_breadth", b.hand_breadth);
  m["slots"] = std::to_string(config.devices.size());

  std::map<std::string, std::string> texts;  // profile name → TOML
  std::set<std::string> slots;
  for (std::size_t i = 0; i < config.devices.size(); ++i) {
    const PipelineDevice& d = config.devices[i];
    const std::string where = "slot " + std::to_string(i) + " '" + d.slot + "'";
    if (!slots.insert(d.slot).second) {
      error = where + ": duplicate slot name";
      return false;
    }
    if (d.slot.find('/') != std::string::npos) {
      error = where + ": slot names may not contain '/'";
      return false;
    }
    m[slot_key(i, "name")] = d.slot;
    m[slot_key(i, "profile")] = d.profile.name;
    m[slot_key(i, "profile_file")] = d.profile.file;
    const auto a = attached.find(d.slot);
    m[slot_key(i, "device_id")] = a == attached.end() ? "" : a->second;
    for (std::size_t k = 0; k < d.profile.imus.size(); ++k) {
      const std::string imu = "imu." + std::to_string(k) + ".";
      m[slot_key(i, imu + "segment")] = d.profile.imus[k].segment;
      m[slot_key(i, imu + "axes")] = axis_map_text(d.profile.imus[k].axes);
    }
    if (texts.contains(d.profile.name)) continue;
    if (const auto t = profile_texts.find(d.profile.name); t != profile_texts.end()) {
      texts[d.profile.name] = t->second;
    } else if (std::string why;
               auto file = read_text_file(d.profile.file, kMaxSettingsFileBytes, why)) {
      texts[d.profile.name] = std::move(*file);
    } else {
      error = where + ": no text for profile '" + d.profile.name + "' (file '" + d.profile.file +
              "' unreadable and none passed)";
      return false;
    }
  }
  for (const auto& [slot, id] : attached) {
    if (!slots.contains(slot)) {
      error = "device '";
      error += id;
      error += "' attached to unknown slot '";
      error += slot;
      error += "'";
      return false;
    }
  }
  if (const auto& c = config.body_calibration) {
    m["calibration.imus"] = std::to_string(c->imus.size());
    for (std::size_t i = 0; i < c->imus.size(); ++i) {
      const auto& q = c->imus[i].segment_to_sensor;
      m["calibration." + std::to_string(i)] =
          number(q.x()) + " " + number(q.y()) + " " + number(q.z()) + " " + number(q.w()) + " " +
          number(c->imus[i].heading) + " " + (c->imus[i].calibrated ? "1" : "0");
    }
  }

  for (const auto& [name, text] : texts) {
    if (!recorder.attach_profile(name + ".toml", "application/toml", text, t_ns)) {
      error = "profile '" + name + "': attachment refused: " + recorder.last_rejection() +
              recorder.error().message;
      return false;
    }
  }
  for (const PipelineDevice& d : config.devices) {
    if (d.report_descriptor.empty()) continue;
    const std::string_view bytes(reinterpret_cast<const char*>(d.report_descriptor.data()),
                                 d.report_descriptor.size());
    if (!recorder.attach_named(std::string(kDescriptorAttachmentPrefix) + d.slot + ".bin",
                               "application/octet-stream", bytes, t_ns)) {
      error = "slot '" + d.slot + "': descriptor attachment refused: " + recorder.last_rejection() +
              recorder.error().message;
      return false;
    }
  }
  if (!recorder.add_metadata(kPipelineMetadata, m)) {
    error = std::string(kPipelineMetadata) + ": metadata refused: " + recorder.error().message;
    return false;
  }
  return true;
}

std::optional<RecordedPipeline> read_pipeline(const mcap::Reader& reader, std::string& error) {
  error.clear();
  const mcap::StringMap* meta = nullptr;
  for (const auto& m : reader.metadata()) {
    if (m.metadata.name == kPipelineMetadata) meta = &m.metadata.metadata;
  }
  if (!meta) {
    error = "no '" + std::string(kPipelineMetadata) + "' metadata in the recording";
    return std::nullopt;
  }
  Fields f(*meta, error);
  RecordedPipeline out;
  PipelineConfig& c = out.config;
  if (const std::string* v = f.get("version"); v && *v != "1") {
    f.fail("version '" + *v + "' not supported (expected 1)");
  }
  if (auto v = f.integer<std::int64_t>("output_period_ns")) c.output_period_ns = *v;
  if (f.get("output_delay_ns")) {
    if (auto v = f.integer<std::int64_t>("output_delay_ns")) c.output_delay_ns = *v;
  }
  if (const std::string* v = f.get("joint_limits")) {
    if (*v == "true" || *v == "false") {
      c.joint_limits = *v == "true";
    } else {
      f.fail("key 'joint_limits': expected true or false, got '" + *v + "'");
    }
  }
  c.joint_heading = false;
  if (const std::string* v = f.get("joint_heading", false)) {
    if (*v == "true" || *v == "false") {
      c.joint_heading = *v == "true";
    } else {
      f.fail("key 'joint_heading': expected true or false, got '" + *v + "'");
    }
  }
  if (auto v = f.integer<std::int64_t>("degrade.hold_ns")) c.degrade.hold_ns = *v;
  if (auto v = f.integer<std::int64_t>("degrade.decay_ns")) c.degrade.decay_ns = *v;
  if (auto v = f.real("body.height")) c.body.height = *v;
  c.body.shoulder_width = f.real("body.shoulder_width", false);
  c.body.upper_arm = f.real("body.upper_arm", false);
  c.body.forearm = f.real("body.forearm", false);
  c.body.hand_length = f.real("body.hand_length", false);
  c.body.hand_breadth = f.real("body.hand_breadth", false);
  const auto slots = f.integer<std::size_t>("slots");
  if (!f.ok()) return std::nullopt;
  if (*slots > 1024) {
    f.fail("slots = " + std::to_string(*slots) + " (at most 1024)");
    return std::nullopt;
  }

  std::map<std::string, ProfileLoadResult> parsed;  // profile name → result
  for (std::size_t i = 0; i < *slots; ++i) {
    const std::string where = "slot " + std::to_string(i);
    const std::string* name = f.get(slot_key(i, "name"));
    const std::string* profile = f.get(slot_key(i, "profile"));
    const std::string* file = f.get(slot_key(i, "profile_file"));
    const std::string* device = f.get(slot_key(i, "device_id"));
    if (!f.ok()) return std::nullopt;
    const std::string label = where + " '" + *name + "'";
    auto it = parsed.find(*profile);
    if (it == parsed.end()) {
      const std::string att = std::string(kProfileAttachmentPrefix) + *profile + ".toml";
      const mcap::Attachment* a = find_attachment(reader, att);
      if (!a) {
        std::string message = label;
        message += ": attachment '";
        message += att;
        message += "' missing";
        f.fail(std::move(message));
        return std::nullopt;
      }
      const std::string text(a->data.begin(), a->data.end());
      it = parsed.emplace(*profile, parse_profile(text, *file)).first;
    }
    const ProfileLoadResult& r = it->second;
    if (!r.profile) {
      f.fail(label + ": profile '" + *profile + "' does not parse: " +
             (r.errors.empty() ? std::string("unknown error") : r.errors.front().to_string()));
      return std::nullopt;
    }
    PipelineDevice d;
    d.slot = *name;
    d.profile = *r.profile;
    for (std::size_t k = 0; k < d.profile.imus.size(); ++k) {
      const std::string imu = "imu." + std::to_string(k) + ".";
      const std::string* seg = f.get(slot_key(i, imu + "segment"));
      const std::string* axes = f.get(slot_key(i, imu + "axes"));
      if (!f.ok()) return std::nullopt;
      std::string why;
      const auto map = AxisMap::parse(*axes, why);
      if (!map) {
        std::string message = label;
        message += ": key '";
        message += slot_key(i, imu + "axes");
        message += "': ";
        message += why;
        f.fail(std::move(message));
        return std::nullopt;
      }
      d.profile.imus[k].segment = *seg;
      d.profile.imus[k].axes = *map;
    }
    if (const mcap::Attachment* a =
            find_attachment(reader, std::string(kDescriptorAttachmentPrefix) + *name + ".bin")) {
      d.report_descriptor = a->data;
    }
    if (!device->empty()) out.attached[*name] = *device;
    c.devices.push_back(std::move(d));
  }

  if (meta->contains("calibration.imus")) {
    const auto n = f.integer<std::size_t>("calibration.imus");
    if (!n) return std::nullopt;
    if (*n > 1024) {
      f.fail("calibration.imus = " + std::to_string(*n) + " (at most 1024)");
      return std::nullopt;
    }
    fusion::BodyCalibration cal;
    for (std::size_t i = 0; i < *n; ++i) {
      const std::string key = "calibration." + std::to_string(i);
      const std::string* v = f.get(key);
      if (!v) return std::nullopt;
      std::array<double, 5> x{};
      int flag = -1;
      const char* p = v->data();
      const char* end = v->data() + v->size();
      bool good = true;
      for (double& d : x) {
        while (p < end && *p == ' ') ++p;
        const auto r = std::from_chars(p, end, d);
        if (r.ec != std::errc{} || !std::isfinite(d)) good = false;
        p = r.ptr;
      }
      while (p < end && *p == ' ') ++p;
      if (good && p + 1 == end && (*p == '0' || *p == '1')) flag = *p - '0';
      if (!good || flag < 0) {
        f.fail("key '" + key + "': expected 'qx qy qz qw heading 0|1', got '" + *v + "'");
        return std::nullopt;
      }
      fusion::BodyCalibration::Imu imu;
      imu.segment_to_sensor = Eigen::Quaterniond(x[3], x[0], x[1], x[2]);
      imu.heading = x[4];
      imu.calibrated = flag == 1;
      cal.imus.push_back(imu);
    }
    c.body_calibration = std::move(cal);
  }
  return out;
}

}  // namespace demtrack::sim
