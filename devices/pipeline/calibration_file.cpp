#include "devices/pipeline/calibration_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <sstream>
#include <system_error>

#include "devices/text_file.hpp"
#include "devices/toml/toml_checker.hpp"

namespace demtrack {
namespace {

constexpr double kUnitTolerance =
    1e-6;  // |‖q‖ − 1| accepted (17-digit text round-trips far tighter)
constexpr double kPi = 3.14159265358979323846;

const char* const kSideNames[2] = {"left", "right"};

struct BodyField {
  const char* key;
  std::optional<double> skel::BodyMeasurements::*field;
};
constexpr BodyField kOptionalBody[] = {
    {"shoulder_width", &skel::BodyMeasurements::shoulder_width},
    {"upper_arm", &skel::BodyMeasurements::upper_arm},
    {"forearm", &skel::BodyMeasurements::forearm},
    {"hand_length", &skel::BodyMeasurements::hand_length},
    {"hand_breadth", &skel::BodyMeasurements::hand_breadth},
};

// ---------------------------------------------------------------- writing

std::string number(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string s = buf;
  // TOML needs a '.' or an exponent to read a float back as a float.
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

std::string toml_string(std::string_view s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    switch (ch) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (c < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  return out + "\"";
}

// Why a calibration cannot be written, or nullopt.
std::optional<std::string> unwritable(const UserCalibration& c) {
  auto finite = [](std::optional<double> v) { return !v || std::isfinite(*v); };
  if (!std::isfinite(c.body.height)) return "body.height is not finite";
  for (const BodyField& f : kOptionalBody) {
    if (!finite(c.body.*f.field)) return std::string("body.") + f.key + " is not finite";
  }
  for (std::size_t i = 0; i < c.imus.size(); ++i) {
    const auto& e = c.imus[i].calibration;
    const std::string who = "imu[" + std::to_string(i) + "] (" + c.imus[i].slot + ")";
    if (!e.segment_to_sensor.coeffs().allFinite() || !std::isfinite(e.heading))
      return who + " has a non-finite value";
    if (std::abs(e.segment_to_sensor.norm() - 1.0) > kUnitTolerance)
      return who + ": segment_to_sensor is not a unit quaternion";
  }
  return std::nullopt;
}

// ---------------------------------------------------------------- reading

void read_body(TomlChecker& r, const toml::table& root, UserCalibration& c) {
  if (r.required(root, "", "body", "a [body] table") == nullptr) return;
  const toml::table* b = r.table(root, "", "body");
  if (b == nullptr) return;
  std::vector<std::string_view> keys = {"height"};
  for (const BodyField& f : kOptionalBody) keys.emplace_back(f.key);
  r.allow_keys(*b, "body", keys);
  bool ok = true;
  if (const auto h = r.number(*b, "body", "height", true))
    c.body.height = *h;
  else
    ok = false;
  for (const BodyField& f : kOptionalBody) {
    if (b->get(f.key) == nullptr) continue;
    if (const auto v = r.number(*b, "body", f.key, false))
      c.body.*f.field = *v;
    else
      ok = false;
  }
  if (ok) {
    if (const auto why = skel::validate(c.body)) r.error(b->source(), "body", *why);
  }
}

void read_imus(TomlChecker& r, const toml::table& root, UserCalibration& c,
               const std::vector<fusion::ImuBinding>* bindings) {
  // No [[imu]]: a station without IMUs (gloves only).
  const auto entries = r.tables(root, "", "imu");
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const toml::table* t = entries[i];
    if (t == nullptr) continue;
    const std::string path = TomlChecker::indexed("imu", i);
    r.allow_keys(*t, path, {"slot", "sensor", "segment_to_sensor", "heading", "calibrated"});
    UserCalibration::Imu imu;
    bool ok = true;
    if (const auto s = r.non_empty_string(*t, path, "slot", true, "a slot name"))
      imu.slot = *s;
    else
      ok = false;
    if (const auto s = r.integer(*t, path, "sensor", true, 0, 255))
      imu.sensor = static_cast<std::uint8_t>(*s);
    else
      ok = false;
    if (const toml::node* q = r.required(*t, path, "segment_to_sensor", "an array [w, x, y, z]")) {
      const std::string key = path + ".segment_to_sensor";
      const toml::array* qa = q->as_array();
      if (qa == nullptr || qa->size() != 4) {
        r.error(q->source(), key,
                qa == nullptr
                    ? "expected an array [w, x, y, z], found " + std::string(toml_type_name(*q))
                    : "expected 4 numbers [w, x, y, z], found " + std::to_string(qa->size()));
        ok = false;
      } else {
        double v[4];
        bool finite = true;
        for (std::size_t k = 0; k < 4; ++k) {
          const auto x = r.number_value(*qa->get(k), TomlChecker::indexed(key, k));
          finite &= x.has_value();
          v[k] = x.value_or(0.0);
        }
        if (finite) {
          const Eigen::Quaterniond quat(v[0], v[1], v[2], v[3]);
          if (std::abs(quat.norm() - 1.0) > kUnitTolerance) {
            char buf[96];
            std::snprintf(buf, sizeof buf, "expected a unit quaternion, found norm %.9g",
                          quat.norm());
            r.error(q->source(), key, buf);
            ok = false;
          }
          imu.calibration.segment_to_sensor = quat;
        } else {
          ok = false;
        }
      }
    } else {
      ok = false;
    }
    if (const auto h = r.number(*t, path, "heading", true)) {
      if (std::abs(*h) > kPi + 1e-12) {
        r.error(t->get("heading")->source(), path + ".heading",
                "expected an angle in [-pi, pi] rad, found " + number(*h));
        ok = false;
      }
      imu.calibration.heading = *h;
    } else {
      ok = false;
    }
    if (const auto b = r.boolean(*t, path, "calibrated", true))
      imu.calibration.calibrated = *b;
    else
      ok = false;
    if (!ok) continue;
    for (const UserCalibration::Imu& other : c.imus) {
      if (other.slot == imu.slot && other.sensor == imu.sensor) {
        r.error(t->source(), path,
                "duplicate entry for slot '" + imu.slot + "' sensor " + std::to_string(imu.sensor));
        ok = false;
      }
    }
    if (ok && bindings) {
      const bool known = std::any_of(bindings->begin(), bindings->end(), [&](const auto& b) {
        return b.device_id == imu.slot && b.sensor == imu.sensor;
      });
      if (!known) {
        r.error(t->source(), path,
                "slot '" + imu.slot + "' sensor " + std::to_string(imu.sensor) +
                    " is not an IMU binding of this configuration");
        ok = false;
      }
    }
    if (ok) c.imus.push_back(std::move(imu));
  }
}

bool is_utc_timestamp(const std::string& s) {
  static constexpr std::string_view kShape = "dddd-dd-ddTdd:dd:ddZ";
  if (s.size() != kShape.size()) return false;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const bool digit = s[i] >= '0' && s[i] <= '9';
    if (kShape[i] == 'd' ? !digit : s[i] != kShape[i]) return false;
  }
  return true;
}

// GloveCalibration::parse accepts "coupling=nan"; the file must not.
std::optional<std::string> non_finite_coupling(const std::string& text, int* line) {
  std::istringstream in(text);
  std::string l;
  *line = 0;
  while (std::getline(in, l)) {
    ++*line;
    const auto at = l.find("coupling=");
    if (at == std::string::npos) continue;
    const std::string v = l.substr(at + 9, l.find(' ', at) - at - 9);
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (end != v.c_str() && !std::isfinite(x)) return "coupling '" + v + "' is not finite";
  }
  return std::nullopt;
}

void read_gloves(TomlChecker& r, const toml::table& root, UserCalibration& c) {
  const toml::table* g = r.table(root, "", "glove");
  if (g == nullptr) return;
  r.allow_keys(*g, "glove", {"left", "right"});
  for (std::size_t side = 0; side < 2; ++side) {
    const std::string path = std::string("glove.") + kSideNames[side];
    const toml::table* t = r.table(*g, "glove", kSideNames[side]);
    if (t == nullptr) continue;
    r.allow_keys(*t, path, {"calibration"});
    const auto text = r.string(*t, path, "calibration", true);
    if (!text) continue;
    const toml::source_region& at = t->get("calibration")->source();
    // The multi-line string's first line follows the line of its """.
    int line = 0;
    std::string why;
    if (auto bad = non_finite_coupling(*text, &line)) {
      toml::source_region place = at;
      place.begin.line += static_cast<toml::source_index>(line);
      place.begin.column = 1;
      r.error(place, path + ".calibration", "line " + std::to_string(line) + ": " + *bad);
      continue;
    }
    auto parsed = fusion::GloveCalibration::parse(*text, &why);
    if (!parsed) {
      // Point at the offending line inside the string ("glove
      // calibration line N: ...").
      toml::source_region place = at;
      static constexpr std::string_view kPrefix = "glove calibration line ";
      if (why.rfind(kPrefix, 0) == 0) {
        place.begin.line +=
            static_cast<toml::source_index>(std::strtol(why.c_str() + kPrefix.size(), nullptr, 10));
        place.begin.column = 1;
      }
      r.error(place, path + ".calibration", why);
      continue;
    }
    c.gloves[side] = std::move(*parsed);
  }
}

}  // namespace

UserCalibration capture_calibration(const fusion::Fuser& fuser, std::string user) {
  UserCalibration c;
  c.user = std::move(user);
  c.body = fuser.config().body;
  const auto& bindings = fuser.config().imus;
  const auto& body = fuser.body_calibration();
  for (std::size_t i = 0; i < bindings.size() && i < body.imus.size(); ++i)
    c.imus.push_back({bindings[i].device_id, bindings[i].sensor, body.imus[i]});
  for (std::size_t side = 0; side < 2; ++side) {
    // glove_calibration() is non-const in the fuser's API; reading it
    // changes nothing.
    auto& g = const_cast<fusion::Fuser&>(fuser).glove_calibration(static_cast<skel::Side>(side));
    if (g.calibrated()) c.gloves[side] = g;
  }
  return c;
}

std::optional<fusion::BodyCalibration> body_calibration_for(
    const UserCalibration& c, const std::vector<fusion::ImuBinding>& bindings, std::string* error) {
  fusion::BodyCalibration out;
  out.imus.resize(bindings.size());
  std::string unknown;
  for (const UserCalibration::Imu& e : c.imus) {
    bool found = false;
    for (std::size_t i = 0; i < bindings.size(); ++i) {
      if (bindings[i].device_id == e.slot && bindings[i].sensor == e.sensor) {
        out.imus[i] = e.calibration;
        found = true;
      }
    }
    if (!found)
      unknown += (unknown.empty() ? "" : ", ") + e.slot + " sensor " + std::to_string(e.sensor);
  }
  if (!unknown.empty()) {
    if (error) *error = "calibration names IMU bindings this configuration lacks: " + unknown;
    return std::nullopt;
  }
  return out;
}

std::optional<std::string> apply_calibration(const UserCalibration& c, fusion::Fuser& fuser) {
  std::string error;
  const auto body = body_calibration_for(c, fuser.config().imus, &error);
  if (!body) return error;
  fuser.set_body_calibration(*body);
  for (std::size_t side = 0; side < 2; ++side) {
    if (c.gloves[side]) fuser.glove_calibration(static_cast<skel::Side>(side)) = *c.gloves[side];
  }
  return std::nullopt;
}

std::string format_calibration(const UserCalibration& c) {
  std::ostringstream out;
  out << "# demtrack user calibration (devices/pipeline/calibration_file.hpp)\n";
  out << "format_version = " << c.format_version << "\n";
  out << "user = " << toml_string(c.user) << "\n";
  out << "written = " << toml_string(c.written) << "\n\n";
  out << "[body]\n";
  out << "height = " << number(c.body.height) << "\n";
  for (const BodyField& f : kOptionalBody) {
    if (const auto& v = c.body.*f.field) out << f.key << " = " << number(*v) << "\n";
  }
  for (const UserCalibration::Imu& e : c.imus) {
    const Eigen::Quaterniond& q = e.calibration.segment_to_sensor;
    out << "\n[[imu]]\n";
    out << "slot = " << toml_string(e.slot) << "\n";
    out << "sensor = " << static_cast<int>(e.sensor) << "\n";
    out << "segment_to_sensor = [" << number(q.w()) << ", " << number(q.x()) << ", "
        << number(q.y()) << ", " << number(q.z()) << "]\n";
    out << "heading = " << number(e.calibration.heading) << "\n";
    out << "calibrated = " << (e.calibration.calibrated ? "true" : "false") << "\n";
  }
  for (std::size_t side = 0; side < 2; ++side) {
    if (!c.gloves[side]) continue;
    // serialize() writes sensor names, numbers, ':', '=', spaces and
    // newlines only: safe inside a TOML multi-line basic string.
    out << "\n[glove." << kSideNames[side] << "]\n";
    out << "calibration = \"\"\"\n" << c.gloves[side]->serialize() << "\"\"\"\n";
  }
  return out.str();
}

CalibrationLoadResult parse_calibration(std::string_view text, const std::string& file,
                                        const std::vector<fusion::ImuBinding>* bindings) {
  TomlChecker r(file);
  const auto parsed = r.parse(text);
  if (!parsed) return {std::nullopt, r.take_sorted_errors()};
  const toml::table& root = *parsed;
  UserCalibration c;
  r.allow_keys(root, "", {"format_version", "user", "written", "body", "imu", "glove"});
  if (const auto v = r.integer(root, "", "format_version", true, kCalibrationFormatVersion,
                               kCalibrationFormatVersion))
    c.format_version = static_cast<int>(*v);
  if (const auto u = r.string(root, "", "user", true)) c.user = *u;
  if (const auto w = r.string(root, "", "written", true)) {
    if (!is_utc_timestamp(*w))
      r.error(root.get("written")->source(), "written",
              "expected a UTC time \"YYYY-MM-DDTHH:MM:SSZ\", found \"" + *w + "\"");
    c.written = *w;
  }
  read_body(r, root, c);
  read_imus(r, root, c, bindings);
  read_gloves(r, root, c);
  CalibrationLoadResult result{std::nullopt, r.take_sorted_errors()};
  if (result.errors.empty()) result.calibration = std::move(c);
  return result;
}

CalibrationLoadResult load_calibration(const std::string& path,
                                       const std::vector<fusion::ImuBinding>* bindings) {
  std::string why;
  const auto text = read_text_file(path, kMaxSettingsFileBytes, why);
  if (!text) return CalibrationLoadResult{std::nullopt, {unreadable_file_error(path, why)}};
  return parse_calibration(*text, path, bindings);
}

std::optional<std::string> save_calibration(const UserCalibration& c, const std::string& path) {
  if (auto why = unwritable(c)) return path + ": not saved: " + *why;
  UserCalibration stamped = c;
  if (stamped.written.empty()) stamped.written = utc_timestamp_now();
  const std::string text = format_calibration(stamped);

  // The temporary file sits next to the target so rename() stays within
  // one file system (atomic there).
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  auto fail = [&](const char* step) -> std::optional<std::string> {
    const std::string why = path + ": " + step + ": " + std::generic_category().message(errno);
    ::unlink(tmp.c_str());
    return why;
  };
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0)
    return path + ": cannot create " + tmp + ": " + std::generic_category().message(errno);
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::write(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      ::close(fd);
      return fail("write failed");
    }
    done += static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0) {
    ::close(fd);
    return fail("fsync failed");
  }
  if (::close(fd) != 0) return fail("close failed");
  if (::rename(tmp.c_str(), path.c_str()) != 0) return fail("rename failed");
  // Make the rename itself durable: sync the folder's entry.
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  const int dfd = ::open(folder.empty() ? "." : folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dfd >= 0) {
    ::fsync(dfd);
    ::close(dfd);
  }
  return std::nullopt;
}

std::string utc_timestamp_now() {
  const std::time_t now = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace demtrack
