#include "daemon/cli/devices_command.hpp"

#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <iostream>
#include <memory>
#include <system_error>
#include <tuple>

#include "daemon/station/permission_hint.hpp"
#include "daemon/station/profile_match.hpp"
#include "drivers/can_transport.hpp"
#include "drivers/hid_transport.hpp"
#include "drivers/usb_transport.hpp"

namespace demtrack::daemon {

namespace {

std::string_view transport_name(Transport t) {
  switch (t) {
    case Transport::hid: return "hid";
    case Transport::usb: return "usb";
    case Transport::can: return "can";
    default: return "other";
  }
}

// The same fix text as the daemon's live source gives (permission_hint.hpp).
std::string problem_text(const drivers::DeviceInfo& d, const std::string& node, int e) {
  if (e == EACCES || e == EPERM) return permission_hint(d);
  return "cannot open " + node + ": " + std::generic_category().message(e);
}

}  // namespace

int probe_access(const std::string& node) {
  return ::access(node.c_str(), R_OK | W_OK) == 0 ? 0 : errno;
}

std::vector<ListedDevice> classify_devices(std::vector<drivers::DeviceInfo> devices,
                                           const ProfileCatalog& catalog,
                                           const AccessProbe& probe) {
  std::sort(devices.begin(), devices.end(), [](const auto& a, const auto& b) {
    return std::tie(a.transport, a.id, a.path) < std::tie(b.transport, b.id, b.path);
  });
  std::vector<ListedDevice> out;
  for (auto& d : devices) {
    ListedDevice l;
    if (d.id.empty()) drivers::make_device_id(d);
    l.profiles = matching_profiles(catalog, d);
    l.node = device_node(d);
    if (!l.node.empty()) {
      if (const int e = probe(l.node); e != 0) l.problem = problem_text(d, l.node, e);
    }
    l.info = std::move(d);
    out.push_back(std::move(l));
  }
  return out;
}

namespace {

void print_none_found(const ProfileCatalog& catalog, const DevicesOptions& looked,
                      std::ostream& out) {
  std::string where;
  std::string skipped;
  const auto add = [](std::string& list, std::string_view what) {
    list += (list.empty() ? "" : ", ") + std::string(what);
  };
  (looked.hid ? add(where, "HID") : add(skipped, "HID (--no-hid)"));
  (looked.usb ? add(where, "USB") : add(skipped, "USB (--no-usb)"));
  (looked.can ? add(where, "CAN") : add(skipped, "CAN (--no-can)"));
  out << "no devices found on " << (where.empty() ? "no transport" : where);
  if (!skipped.empty()) out << " (not looked at: " << skipped << ")";
  out << "\nWhat to check:\n"
      << "  - the device is plugged in and powered: `lsusb` lists USB devices (gloves and\n"
      << "    Xsens trackers), `ip link` CAN interfaces (bring one up with\n"
      << "    `sudo ip link set can0 up type can bitrate 1000000`)\n"
      << "  - permissions, so demtrackd may open it once it appears: the udev rules\n"
      << "    /usr/lib/udev/rules.d/70-demtrack.rules (installed by the package; from a\n"
      << "    source tree: packaging/udev/70-demtrack.rules), then\n"
      << "    `sudo udevadm control --reload && sudo udevadm trigger`, and group demtrack:\n"
      << "    `sudo usermod -aG demtrack $USER` (log in again)\n"
      << "  - it is a device demtrack has a profile for:\n";
  if (catalog.profiles.empty()) out << "      (no profiles loaded)\n";
  for (const auto& p : catalog.profiles) {
    out << "      " << p.name << ": " << match_in_words(p, p.match, std::nullopt) << '\n';
  }
  out << "    (profile folders: ";
  for (std::size_t i = 0; i < catalog.dirs.size(); ++i) out << (i ? ", " : "") << catalog.dirs[i];
  out << "; --profile-dir adds one)\n";
}

}  // namespace

void print_devices(const std::vector<ListedDevice>& devices, const ProfileCatalog& catalog,
                   const DevicesOptions& looked, std::ostream& out) {
  if (devices.empty()) {
    print_none_found(catalog, looked, out);
    return;
  }
  for (const auto& l : devices) {
    const auto& d = l.info;
    out << transport_name(d.transport) << "  " << d.id << '\n';
    if (d.transport != Transport::can) {
      char ids[32];
      std::snprintf(ids, sizeof ids, "%04x:%04x", d.vendor_id, d.product_id);
      out << "    " << ids;
      if (!d.manufacturer.empty() || !d.product.empty())
        out << "  " << d.manufacturer << (d.manufacturer.empty() ? "" : " ") << d.product;
      out << '\n';
    }
    out << "    path " << d.path;
    if (!d.bus_path.empty()) out << "  port " << d.bus_path;
    if (d.interface_number >= 0) out << "  interface " << d.interface_number;
    if (d.usage_page != 0) {
      char usage[32];
      std::snprintf(usage, sizeof usage, "  usage %04x:%04x", d.usage_page, d.usage);
      out << usage;
    }
    out << '\n';
    out << "    profile ";
    if (l.profiles.empty()) {
      out << "(none matches)";
    } else {
      for (std::size_t i = 0; i < l.profiles.size(); ++i) out << (i ? ", " : "") << l.profiles[i];
    }
    out << '\n';
    if (l.problem) out << "    ! " << *l.problem << '\n';
  }
}

int run_devices_command(const DevicesOptions& options, std::ostream& out, std::ostream& err) {
  const ProfileCatalog catalog = load_profile_catalog(profile_search_dirs(options.profile_dirs));
  for (const auto& e : catalog.errors) err << "warning: profile skipped: " << e.to_string() << '\n';
  std::vector<drivers::DeviceInfo> all;
  const auto add = [&all](std::vector<drivers::DeviceInfo> v) {
    for (auto& d : v) all.push_back(std::move(d));
  };
  if (options.hid) add(drivers::HidBackend().enumerate());
  if (options.usb) {
    const auto usb = drivers::UsbBackend::create();
    if (usb->ok()) {
      add(usb->enumerate());
    } else {
      err << "warning: USB enumeration unavailable"
          << (usb->init_error() ? ": " + usb->init_error()->message : std::string()) << '\n';
    }
  }
  if (options.can) add(drivers::CanBackend().enumerate());
  const auto listed = classify_devices(std::move(all), catalog, probe_access);
  print_devices(listed, catalog, options, out);
  const bool problems = std::any_of(listed.begin(), listed.end(),
                                    [](const auto& l) { return l.problem.has_value(); });
  return problems ? 2 : 0;
}

void add_devices_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<DevicesOptions>();
  auto no_hid = std::make_shared<bool>(false);
  auto no_usb = std::make_shared<bool>(false);
  auto no_can = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand(
      "devices", "List attached HID, USB and CAN devices, their ids and matching profiles");
  cmd->footer(
      "With none found it says what to check (cabling, udev rules and group, the known "
      "devices).\nExit codes: 0 listed (also when none is found); 2 a device is present but "
      "cannot be opened (its line says why and how to fix it).");
  cmd->add_option("--profile-dir", opts->profile_dirs,
                  "extra profile folder, searched before the built-in profiles (repeatable)");
  cmd->add_flag("--no-hid", *no_hid, "skip HID devices");
  cmd->add_flag("--no-usb", *no_usb, "skip USB devices");
  cmd->add_flag("--no-can", *no_can, "skip CAN interfaces");
  cmd->callback([opts, no_hid, no_usb, no_can, &exit_code] {
    DevicesOptions o = *opts;
    o.hid = !*no_hid;
    o.usb = !*no_usb;
    o.can = !*no_can;
    exit_code = run_devices_command(o, std::cout, std::cerr);
  });
}

}  // namespace demtrack::daemon
