#include "devices/profiles/device_profile.hpp"

#include <algorithm>
#include <filesystem>

#include "devices/text_file.hpp"
#include "devices/toml/toml_checker.hpp"
#include "fusion/skeleton.hpp"

namespace demtrack {

namespace {

const std::vector<std::string_view> kCodecs = {"5dt-ultra", "hid-sensor", "xbus", "mti-can"};
const std::vector<std::string_view> kSegments = {
    "pelvis",         "spine",           "chest",         "head",
    "left_shoulder",  "left_upper_arm",  "left_forearm",  "left_hand",
    "right_shoulder", "right_upper_arm", "right_forearm", "right_hand"};
// The OpenXR hand joint names, as the skeleton spells them.
const std::vector<std::string_view> kJoints = [] {
  std::vector<std::string_view> v;
  for (std::size_t h = 0; h < skel::kHandJointCount; ++h) {
    v.push_back(skel::hand_joint_name(static_cast<skel::HandJoint>(h)));
  }
  return v;
}();

std::vector<std::string_view> glove_sensor_names() {
  std::vector<std::string_view> v;
  for (std::size_t i = 0; i < kGloveSensorCount; ++i)
    v.push_back(to_string(static_cast<GloveSensor>(i)));
  return v;
}

bool is_near_sensor(GloveSensor s) {
  return s == GloveSensor::thumb_near || s == GloveSensor::index_near ||
         s == GloveSensor::middle_near || s == GloveSensor::ring_near ||
         s == GloveSensor::little_near;
}

std::vector<std::string_view> data_type_names() {
  return {"packet_counter", "sample_time_fine", "sample_time_coarse",
          "quaternion",     "rotation_matrix",  "euler",
          "delta_v",        "acceleration",     "free_acceleration",
          "rate_of_turn",   "delta_q",          "magnetic_field",
          "status_byte",    "status_word"};
}

std::vector<std::string_view> mti_can_names() {
  std::vector<std::string_view> v;
  for (std::size_t i = 0; i < kMtiCanMessageCount; ++i)
    v.push_back(dbc_name(static_cast<MtiCanMessage>(i)));
  return v;
}

void parse_match(TomlChecker& c, const toml::table& root, DeviceProfile& p) {
  if (c.required(root, "", "match", "a [match] table") == nullptr) return;
  const toml::table* m = c.table(root, "", "match");
  if (m == nullptr) return;
  const std::string path = "match";
  c.allow_keys(*m, path,
               {"transport", "vid", "pid", "serial", "interface", "usage_page", "usage",
                "manufacturer", "product", "can_interface", "can_id", "can_mask", "can_extended"});
  auto& d = p.match;
  if (const auto t = c.choice(*m, path, "transport", true, {"hid", "usb", "can"})) {
    d.transport = *t == "hid" ? Transport::hid : *t == "usb" ? Transport::usb : Transport::can;
  }
  if (const auto v = c.integer(*m, path, "vid", false, 0, 0xFFFF, RangeStyle::with_hex))
    d.vid = static_cast<std::uint16_t>(*v);
  if (const toml::node* pid = m->get("pid")) {
    if (const toml::array* a = pid->as_array()) {
      if (a->empty()) c.error(pid->source(), "match.pid", "expected at least one product id");
      for (std::size_t i = 0; i < a->size(); ++i) {
        if (const auto v = c.integer_value(*a->get(i), TomlChecker::indexed("match.pid", i), 0,
                                           0xFFFF, RangeStyle::with_hex)) {
          d.pids.push_back(static_cast<std::uint16_t>(*v));
        }
      }
    } else if (const auto v = c.integer_value(*pid, "match.pid", 0, 0xFFFF, RangeStyle::with_hex)) {
      d.pids.push_back(static_cast<std::uint16_t>(*v));
    }
  }
  d.serial = c.string(*m, path, "serial", false);
  if (const auto v = c.integer(*m, path, "interface", false, 0, 255))
    d.interface = static_cast<int>(*v);
  if (const auto v = c.integer(*m, path, "usage_page", false, 0, 0xFFFF, RangeStyle::with_hex))
    d.usage_page = static_cast<std::uint16_t>(*v);
  if (const auto v = c.integer(*m, path, "usage", false, 0, 0xFFFF, RangeStyle::with_hex))
    d.usage = static_cast<std::uint16_t>(*v);
  d.manufacturer = c.string(*m, path, "manufacturer", false);
  d.product = c.string(*m, path, "product", false);
  d.can_interface = c.string(*m, path, "can_interface", false);
  if (const auto e = c.boolean(*m, path, "can_extended", false)) d.can_extended = *e;
  const std::int64_t id_max = d.can_extended ? 0x1FFFFFFF : 0x7FF;
  if (const auto v = c.integer(*m, path, "can_id", false, 0, id_max, RangeStyle::with_hex))
    d.can_id = static_cast<std::uint32_t>(*v);
  if (const auto v = c.integer(*m, path, "can_mask", false, 0, id_max, RangeStyle::with_hex)) {
    d.can_mask = static_cast<std::uint32_t>(*v);
  } else if (d.can_id) {
    d.can_mask = static_cast<std::uint32_t>(id_max);
  }

  // Combinations: what identifies a device on each transport.
  const bool usbish = d.transport != Transport::can;
  const auto only = [&](std::string_view key, bool ok, std::string_view why) {
    if (!ok && m->get(key) != nullptr)
      c.error(m->get(key)->source(), "match." + std::string(key), std::string(why));
  };
  only("vid", usbish, "only valid with transport \"usb\" or \"hid\"");
  only("pid", usbish, "only valid with transport \"usb\" or \"hid\"");
  only("interface", usbish, "only valid with transport \"usb\" or \"hid\"");
  only("manufacturer", usbish, "only valid with transport \"usb\" or \"hid\"");
  only("product", usbish, "only valid with transport \"usb\" or \"hid\"");
  only("serial", usbish, "only valid with transport \"usb\" or \"hid\"");
  only("usage_page", d.transport == Transport::hid, "only valid with transport \"hid\"");
  only("usage", d.transport == Transport::hid, "only valid with transport \"hid\"");
  for (const auto k : {"can_interface", "can_id", "can_mask", "can_extended"}) {
    only(k, !usbish, "only valid with transport \"can\"");
  }
  if (usbish && m->get("vid") == nullptr && m->get("usage_page") == nullptr) {
    c.error(m->source(), "match.vid", "missing; a usb/hid match needs vid (or usage_page for hid)");
  }
  if (!usbish && m->get("can_interface") == nullptr) {
    c.error(m->source(), "match.can_interface",
            "missing; a can match needs the SocketCAN interface (\"can0\")");
  }
  if (d.can_id && (*d.can_id & ~d.can_mask) != 0) {
    c.error(m->get("can_id")->source(), "match.can_id",
            "has bits outside can_mask; they could never match");
  }
}

void parse_xbus(TomlChecker& c, const toml::table& t, DeviceProfile& p) {
  c.allow_keys(t, "xbus", {"output", "setup", "out_endpoint"});
  XbusProfileOptions o;
  if (const auto s = c.choice(t, "xbus", "setup", false, {"configure", "none"}))
    o.setup = *s == "none" ? XbusSetup::none : XbusSetup::configure;
  if (const auto e = c.integer(t, "xbus", "out_endpoint", false, 0, 0x0F, RangeStyle::with_hex))
    o.out_endpoint = static_cast<std::uint8_t>(*e);
  const toml::node* n =
      c.required(t, "xbus", "output", "an array of output tables ([[xbus.output]])");
  if (n == nullptr) return;
  const auto items = c.tables(t, "xbus", "output");
  if (n->is_array() && items.empty()) {
    c.error(n->source(), "xbus.output", "expected a non-empty array of tables ([[xbus.output]])");
    return;
  }
  if (items.size() > xbus::kMaxOutputItems) {
    c.error(n->source(), "xbus.output",
            "has " + std::to_string(items.size()) + " items; an MTi takes at most 32");
  }
  for (std::size_t i = 0; i < items.size(); ++i) {
    if (items[i] == nullptr) continue;
    const toml::table* e = items[i];
    const std::string path = TomlChecker::indexed("xbus.output", i);
    c.allow_keys(*e, path, {"data", "precision", "frame", "rate_hz"});
    xbus::OutputItem item;
    if (const auto d = c.choice(*e, path, "data", true, data_type_names())) {
      item.type = *xbus::data_type_from_string(*d);
    }
    if (const auto pr =
            c.choice(*e, path, "precision", false, {"float32", "fp1220", "fp1632", "float64"})) {
      item.precision = *xbus::precision_from_string(*pr);
      if (!xbus::is_floating(item.type)) {
        c.error(
            e->get("precision")->source(), path + ".precision",
            "only valid for floating-point data, not " + std::string(xbus::to_string(item.type)));
      }
    }
    if (const auto f = c.choice(*e, path, "frame", false, {"enu", "ned", "nwu"})) {
      item.frame = *f == "enu" ? EarthFrame::enu : *f == "ned" ? EarthFrame::ned : EarthFrame::nwu;
      if (!xbus::is_earth_framed(item.type)) {
        c.error(e->get("frame")->source(), path + ".frame",
                "only valid for earth-frame data (quaternion, rotation_matrix, euler, "
                "free_acceleration)");
      }
    }
    if (const auto r = c.integer(*e, path, "rate_hz", true, 0, 0xFFFF))
      item.rate_hz = static_cast<std::uint16_t>(*r);
    for (const auto& prev : o.output.items) {
      if (prev.type == item.type) {
        c.error(e->source(), path + ".data",
                "'" + std::string(xbus::to_string(item.type)) + "' listed twice");
      }
    }
    o.output.items.push_back(item);
  }
  p.xbus = std::move(o);
}

void parse_mti_can(TomlChecker& c, const toml::table& t, DeviceProfile& p,
                   const std::string& file) {
  c.allow_keys(t, "mti_can", {"dbc", "group"});
  MtiCanProfileOptions o;
  if (const auto d = c.string(t, "mti_can", "dbc", true)) {
    const std::filesystem::path path(*d);
    o.dbc = path.is_absolute()
                ? path.string()
                : (std::filesystem::path(file).parent_path() / path).lexically_normal().string();
  }
  if (const auto group = c.choices(t, "mti_can", "group", false, mti_can_names())) {
    for (const auto& name : *group) o.group.push_back(*mti_can_message_from_name(name));
  }
  p.mti_can = std::move(o);
}

void parse_glove_5dt(TomlChecker& c, const toml::table& t, DeviceProfile& p) {
  c.allow_keys(t, "glove_5dt", {"hand", "sensors"});
  Glove5dtProfileOptions o;
  if (const auto h = c.choice(t, "glove_5dt", "hand", true, {"left", "right"}))
    o.hand = *h == "left" ? Hand::left : Hand::right;
  if (const auto s = c.integer(t, "glove_5dt", "sensors", true, 5, 14)) {
    if (*s != 5 && *s != 14) {
      c.error(t.get("sensors")->source(), "glove_5dt.sensors",
              "expected 5 or 14, found " + std::to_string(*s));
    }
    o.sensors = static_cast<int>(*s);
  }
  p.glove_5dt = o;
}

void parse_channels(TomlChecker& c, const toml::table& root, DeviceProfile& p) {
  const auto imus = c.tables(root, "", "imu");
  for (std::size_t i = 0; i < imus.size(); ++i) {
    if (imus[i] == nullptr) continue;
    const std::string path = TomlChecker::indexed("imu", i);
    const toml::table& t = *imus[i];
    c.allow_keys(t, path, {"sensor", "segment", "axes"});
    ImuChannel ch;
    if (const auto s = c.integer(t, path, "sensor", false, 0, 255))
      ch.sensor = static_cast<std::uint8_t>(*s);
    if (const auto s = c.choice(t, path, "segment", true, kSegments)) ch.segment = *s;
    if (const auto a = c.string(t, path, "axes", false)) {
      std::string why;
      if (const auto m = AxisMap::parse(*a, why)) {
        ch.axes = *m;
      } else {
        c.error(t.get("axes")->source(), path + ".axes", why);
      }
    }
    for (const auto& prev : p.imus) {
      if (prev.sensor == ch.sensor)
        c.error(t.source(), path + ".sensor",
                "sensor " + std::to_string(ch.sensor) + " mapped twice");
    }
    p.imus.push_back(std::move(ch));
  }
  const auto gloves = c.tables(root, "", "glove");
  const auto sensor_names = glove_sensor_names();
  // The 5-sensor glove has only the "near" sensors (PROTOCOLS.md §1).
  const bool five_sensors = p.codec == "5dt-ultra" && p.glove_5dt && p.glove_5dt->sensors == 5;
  for (std::size_t i = 0; i < gloves.size(); ++i) {
    if (gloves[i] == nullptr) continue;
    const std::string path = TomlChecker::indexed("glove", i);
    const toml::table& t = *gloves[i];
    c.allow_keys(t, path, {"sensor", "joint", "motion"});
    GloveChannel ch;
    if (const auto s = c.choice(t, path, "sensor", true, sensor_names)) {
      ch.sensor = static_cast<GloveSensor>(std::find(sensor_names.begin(), sensor_names.end(), *s) -
                                           sensor_names.begin());
      if (five_sensors && !is_near_sensor(ch.sensor)) {
        c.error(t.get("sensor")->source(), path + ".sensor",
                "'" + *s +
                    "' does not exist on a 5-sensor glove; expected one of: thumb_near, "
                    "index_near, middle_near, ring_near, little_near");
      }
    }
    if (const auto j = c.choice(t, path, "joint", true, kJoints)) ch.joint = *j;
    if (const auto m = c.choice(t, path, "motion", false, {"flexion", "abduction"})) {
      ch.motion = *m == "flexion" ? GloveMotion::flexion : GloveMotion::abduction;
    }
    for (const auto& prev : p.gloves) {
      if (prev.sensor == ch.sensor)
        c.error(t.source(), path + ".sensor",
                "sensor '" + std::string(to_string(ch.sensor)) + "' mapped twice");
    }
    p.gloves.push_back(std::move(ch));
  }
}

}  // namespace

Eigen::Matrix3d AxisMap::matrix() const {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  for (int i = 0; i < 3; ++i)
    m(i, source[static_cast<std::size_t>(i)]) = sign[static_cast<std::size_t>(i)];
  return m;
}

std::optional<AxisMap> AxisMap::parse(std::string_view text, std::string& error) {
  AxisMap m;
  std::array<bool, 3> target_seen{};
  std::array<bool, 3> source_seen{};
  std::string compact;
  for (const char ch : text) {
    if (ch != ' ' && ch != '\t') compact += ch;
  }
  std::size_t pos = 0;
  int count = 0;
  const auto axis = [](char ch) { return ch == 'x' ? 0 : ch == 'y' ? 1 : ch == 'z' ? 2 : -1; };
  while (pos < compact.size()) {
    const std::size_t end = std::min(compact.find(',', pos), compact.size());
    const std::string_view item(compact.data() + pos, end - pos);
    // "<axis>=[+|-]<axis>"
    const bool ok = item.size() >= 3 && item[1] == '=' && axis(item[0]) >= 0 &&
                    (item.size() == 3 ? axis(item[2]) >= 0
                                      : item.size() == 4 && (item[2] == '-' || item[2] == '+') &&
                                            axis(item[3]) >= 0);
    if (!ok) {
      error =
          "'" + std::string(item) + "' is not an axis assignment; expected e.g. \"x=-y, y=x, z=z\"";
      return std::nullopt;
    }
    const int t = axis(item[0]);
    const int s = axis(item.back());
    if (target_seen[static_cast<std::size_t>(t)] || source_seen[static_cast<std::size_t>(s)]) {
      error = "axes \"" + std::string(text) +
              "\" use an axis twice; expected a signed permutation of x, y, z";
      return std::nullopt;
    }
    target_seen[static_cast<std::size_t>(t)] = source_seen[static_cast<std::size_t>(s)] = true;
    m.source[static_cast<std::size_t>(t)] = static_cast<std::uint8_t>(s);
    m.sign[static_cast<std::size_t>(t)] = item.size() == 4 && item[2] == '-' ? -1 : 1;
    ++count;
    pos = end + 1;
  }
  if (count != 3) {
    error = "axes \"" + std::string(text) + "\" assign " + std::to_string(count) +
            " axes; expected x, y and z";
    return std::nullopt;
  }
  if (m.matrix().determinant() < 0) {
    error = "axes \"" + std::string(text) +
            "\" are a reflection (left-handed); expected a rotation, e.g. flip two signs";
    return std::nullopt;
  }
  return m;
}

std::string_view to_string(XbusSetup s) {
  switch (s) {
    case XbusSetup::configure: return "configure";
    case XbusSetup::none: return "none";
  }
  return "unknown";
}

const std::vector<std::string_view>& known_codecs() { return kCodecs; }
const std::vector<std::string_view>& body_segments() { return kSegments; }
const std::vector<std::string_view>& hand_joints() { return kJoints; }

ProfileLoadResult parse_profile(std::string_view text, const std::string& file) {
  TomlChecker c(file);
  const auto parsed = c.parse(text);
  if (!parsed) return {std::nullopt, c.take_sorted_errors()};
  const toml::table& root = *parsed;
  DeviceProfile p;
  p.file = file;
  c.allow_keys(
      root, "",
      {"name", "description", "codec", "match", "xbus", "mti_can", "glove_5dt", "imu", "glove"});
  if (const auto n = c.string(root, "", "name", true)) p.name = *n;
  if (const auto d = c.string(root, "", "description", false)) p.description = *d;
  if (const auto k = c.choice(root, "", "codec", true, kCodecs)) p.codec = *k;
  parse_match(c, root, p);

  // Codec options: each codec's table is required for it and an error
  // for any other codec.
  const struct {
    std::string_view table;
    std::string_view codec;
  } kOptionTables[] = {{"xbus", "xbus"}, {"mti_can", "mti-can"}, {"glove_5dt", "5dt-ultra"}};
  for (const auto& o : kOptionTables) {
    const toml::node* n = root.get(o.table);
    if (n != nullptr && !p.codec.empty() && p.codec != o.codec) {
      c.error(n->source(), std::string(o.table),
              "only valid with codec = \"" + std::string(o.codec) + "\" (this profile uses \"" +
                  p.codec + "\")");
      continue;
    }
    if (p.codec != o.codec) continue;
    const toml::table* t = c.table(root, "", o.table);
    if (n == nullptr) {
      c.error(root.source(), std::string(o.table),
              "missing; codec \"" + p.codec + "\" needs a [" + std::string(o.table) + "] table");
      continue;
    }
    if (t == nullptr) continue;
    if (o.table == "xbus") parse_xbus(c, *t, p);
    if (o.table == "mti_can") parse_mti_can(c, *t, p, file);
    if (o.table == "glove_5dt") parse_glove_5dt(c, *t, p);
  }
  parse_channels(c, root, p);

  const bool imu_codec = p.codec == "xbus" || p.codec == "mti-can" || p.codec == "hid-sensor";
  if (imu_codec && !p.gloves.empty()) {
    c.error(root.get("glove")->source(), "glove",
            "codec \"" + p.codec + "\" has no glove sensors; use [[imu]]");
  }
  if (p.codec == "5dt-ultra" && !p.imus.empty()) {
    c.error(root.get("imu")->source(), "imu", "codec \"5dt-ultra\" has no IMU; use [[glove]]");
  }
  ProfileLoadResult r{std::nullopt, c.take_sorted_errors()};
  if (r.errors.empty()) r.profile = std::move(p);
  return r;
}

ProfileLoadResult load_profile(const std::string& path) {
  std::string why;
  const auto text = read_text_file(path, kMaxSettingsFileBytes, why);
  if (!text) return ProfileLoadResult{std::nullopt, {unreadable_file_error(path, why)}};
  return parse_profile(*text, path);
}

std::vector<ProfileLoadResult> load_profile_directory(const std::string& folder) {
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator(folder, ec)) {
    if (e.is_regular_file() && e.path().extension() == ".toml") files.push_back(e.path().string());
  }
  std::sort(files.begin(), files.end());
  std::vector<ProfileLoadResult> out;
  if (ec) {
    ProfileLoadResult r;
    r.errors.push_back(ProfileError{folder, 0, 0, "", "cannot read folder: " + ec.message()});
    out.push_back(std::move(r));
    return out;
  }
  for (const auto& f : files) out.push_back(load_profile(f));
  return out;
}

}  // namespace demtrack
