// [simulation] with its [[simulation.device]] list, and the live [[device]] list.
#include <set>

#include "daemon/config/config_sections.hpp"

namespace demtrack::daemon::config_detail {

namespace {

// The simulated device kinds by their configuration names, in
// sim::SimDeviceKind order (sim/trainee/simulated_trainee.hpp documents them).
const std::vector<std::string_view> kSimKinds = {"glove_5dt_14", "glove_5dt_5", "xsens_usb",
                                                 "xsens_can", "hid_sensor"};

bool is_glove(sim::SimDeviceKind k) {
  return k == sim::SimDeviceKind::glove_5dt_14 || k == sim::SimDeviceKind::glove_5dt_5;
}

// A profile name that must exist in the catalogue.
const DeviceProfile* profile(Context& c, const toml::table& t, const std::string& path,
                             bool required) {
  const auto name = c.check.string(t, path, "profile", required);
  if (!name) return nullptr;
  const DeviceProfile* p = c.profiles.find(*name);
  if (p == nullptr) {
    c.check.error(t.get("profile")->source(), path + ".profile",
                  "profile '" + *name + "' not found; known: " + c.profiles.names());
  }
  return p;
}

// A segment override: a body segment, and only for a profile with IMUs.
std::optional<std::string> segment(Context& c, const toml::table& t, const std::string& path,
                                   const DeviceProfile* p) {
  const auto s = c.check.choice(t, path, "segment", false, body_segments());
  if (s && p != nullptr && p->imus.empty()) {
    c.check.error(t.get("segment")->source(), path + ".segment",
                  "profile '" + p->name + "' has no IMU to place; segment is for IMU profiles");
    return std::nullopt;
  }
  return s;
}

}  // namespace

void parse_simulation(Context& c, const toml::table& t, DaemonConfig& out) {
  const std::string root = "simulation";
  c.check.allow_keys(t, root, {"seed", "session_s", "auto_calibrate", "station", "device"});
  auto& sim = out.simulation;
  if (const auto s = c.check.integer(t, root, "seed", false, 0, INT64_MAX))
    sim.trainee.seed = static_cast<std::uint64_t>(*s);
  if (const auto s = c.check.number(t, root, "session_s", false, 1, 86400))
    sim.trainee.session_s = *s;
  if (const auto a = c.check.boolean(t, root, "auto_calibrate", false)) sim.auto_calibrate = *a;
  const auto devices = c.check.tables(t, root, "device");
  const auto station = c.check.choice(t, root, "station", false, {"standard", "custom"});
  const bool custom = station ? *station == "custom" : !devices.empty();
  if (custom && devices.empty()) {
    c.check.error(ConfigChecker::where(t, "station"), "simulation.device",
                  "missing; station = \"custom\" needs at least one [[simulation.device]]");
  }
  if (!custom && !devices.empty()) {
    c.check.error(
        t.get("device")->source(), "simulation.device",
        "only valid with station = \"custom\" (station \"standard\" has its own devices)");
  }
  std::set<std::string> slots;
  for (std::size_t i = 0; i < devices.size() && custom; ++i) {
    if (devices[i] == nullptr) continue;
    const toml::table& d = *devices[i];
    const std::string path = ConfigChecker::indexed("simulation.device", i);
    c.check.allow_keys(d, path,
                       {"slot", "kind", "segment", "hand", "profile", "device_id", "mount_error",
                        "rate_hz", "can_base_id"});
    sim::SimDeviceSpec spec;
    if (const auto s = c.check.string(d, path, "slot", true)) {
      spec.slot = *s;
      if (!slots.insert(*s).second)
        c.check.error(d.get("slot")->source(), path + ".slot", "slot '" + *s + "' used twice");
    }
    const auto kind = c.check.choice(d, path, "kind", true, kSimKinds);
    if (kind) {
      spec.kind = static_cast<sim::SimDeviceKind>(
          std::find(kSimKinds.begin(), kSimKinds.end(), *kind) - kSimKinds.begin());
    }
    const DeviceProfile* p = profile(c, d, path, false);
    if (p != nullptr) spec.profile = p->name;
    if (const auto h = c.check.choice(d, path, "hand", false, {"left", "right"})) {
      spec.hand = *h == "left" ? Hand::left : Hand::right;
      if (kind && !is_glove(spec.kind))
        c.check.error(d.get("hand")->source(), path + ".hand", "only valid for glove kinds");
    }
    if (const auto s = c.check.choice(d, path, "segment", false, body_segments())) {
      spec.segment = *s;
      if (kind && is_glove(spec.kind))
        c.check.error(d.get("segment")->source(), path + ".segment",
                      "only valid for IMU kinds (a glove's side is `hand`)");
    } else if (kind && !is_glove(spec.kind) && d.get("segment") == nullptr) {
      c.check.error(d.source(), path + ".segment",
                    "missing; an IMU kind needs the body segment it sits on");
    }
    if (const auto s = c.check.string(d, path, "device_id", false)) spec.device_id = *s;
    if (const auto m = c.check.number(d, path, "mount_error", false, 0, 3.14159))
      spec.mount_error = *m;
    if (const auto r = c.check.number(d, path, "rate_hz", false, 1, 1000)) spec.rate_hz = *r;
    if (const auto b = c.check.integer(d, path, "can_base_id", false, 0, 255)) {
      spec.can_base_id = static_cast<std::uint8_t>(*b);
      if (kind && spec.kind != sim::SimDeviceKind::xsens_can)
        c.check.error(d.get("can_base_id")->source(), path + ".can_base_id",
                      "only valid for kind \"xsens_can\"");
    }
    sim.trainee.devices.push_back(std::move(spec));
  }
}

void parse_devices(Context& c, const toml::table& root, DaemonConfig& out) {
  const auto devices = c.check.tables(root, "", "device");
  std::set<std::string> names;
  for (std::size_t i = 0; i < devices.size(); ++i) {
    if (devices[i] == nullptr) continue;
    const toml::table& d = *devices[i];
    const std::string path = ConfigChecker::indexed("device", i);
    c.check.allow_keys(
        d, path, {"name", "profile", "serial", "path", "interface", "can_interface", "segment"});
    LiveDeviceConfig dev;
    if (const auto n = c.check.non_empty_string(d, path, "name", true, "a device name")) {
      dev.slot = *n;
      if (!names.insert(*n).second)
        c.check.error(d.get("name")->source(), path + ".name",
                      "device name '" + *n + "' used twice");
    }
    const DeviceProfile* p = profile(c, d, path, true);
    if (p != nullptr) {
      dev.profile = p->name;
      dev.match = p->match;
    }
    const bool can = p != nullptr && p->match.transport == Transport::can;
    const bool usbish = p != nullptr && !can;
    // A key that narrows the match only where the transport has it.
    const auto only = [&](std::string_view key, bool ok, std::string_view why) {
      if (p != nullptr && !ok && d.get(key) != nullptr)
        c.check.error(d.get(key)->source(), path + "." + std::string(key),
                      "not valid for profile '" + p->name + "' (" + std::string(why) + ")");
    };
    if (const auto s = c.check.string(d, path, "serial", false)) dev.match.serial = *s;
    only("serial", usbish, "a CAN device has no serial");
    if (const auto s = c.check.string(d, path, "path", false)) dev.path = *s;
    only("path", usbish, "a CAN device is found by can_interface");
    if (const auto n = c.check.integer(d, path, "interface", false, 0, 255))
      dev.match.interface = static_cast<int>(*n);
    only("interface", usbish, "a CAN device has no USB interface");
    if (const auto s = c.check.string(d, path, "can_interface", false))
      dev.match.can_interface = *s;
    only("can_interface", can, "only CAN profiles have a can_interface");
    dev.segment = segment(c, d, path, p);
    out.devices.push_back(std::move(dev));
  }
}

}  // namespace demtrack::daemon::config_detail
