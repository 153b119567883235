#include "daemon/station/profile_match.hpp"

#include <cstdio>

namespace demtrack::daemon {

namespace {

std::string hex4(std::uint16_t v) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "%04x", v);
  return buf;
}

}  // namespace

drivers::Acceptor acceptor_for(const DeviceMatch& m) {
  std::vector<drivers::Acceptor> parts{drivers::accept_transport(m.transport)};
  if (m.transport == Transport::can) {
    // A CAN "device" is its network interface (drivers/can_transport.hpp).
    if (m.can_interface) parts.push_back(drivers::accept_path(*m.can_interface));
    return drivers::all_of(std::move(parts));
  }
  if (m.vid) parts.push_back(drivers::accept_vid(*m.vid));
  if (!m.pids.empty()) {
    std::vector<drivers::Acceptor> any;
    for (const auto pid : m.pids) any.push_back(drivers::accept_vid_pid(m.vid.value_or(0), pid));
    if (m.vid) {
      parts.push_back(drivers::any_of(std::move(any)));
    } else {
      // No vid: compare the pid alone.
      const auto pids = m.pids;
      std::string text = "pid in {";
      for (std::size_t i = 0; i < pids.size(); ++i) text += (i ? "," : "") + hex4(pids[i]);
      parts.emplace_back(
          [pids](const drivers::DeviceInfo& d) {
            for (const auto p : pids)
              if (d.product_id == p) return true;
            return false;
          },
          text + "}");
    }
  }
  if (m.serial) parts.push_back(drivers::accept_serial(*m.serial));
  if (m.interface) parts.push_back(drivers::accept_interface(*m.interface));
  if (m.usage_page && m.usage) {
    parts.push_back(drivers::accept_usage(*m.usage_page, *m.usage));
  } else if (m.usage_page) {
    const auto page = *m.usage_page;
    parts.emplace_back([page](const drivers::DeviceInfo& d) { return d.usage_page == page; },
                       "usage_page=" + hex4(page));
  } else if (m.usage) {
    const auto usage = *m.usage;
    parts.emplace_back([usage](const drivers::DeviceInfo& d) { return d.usage == usage; },
                       "usage=" + hex4(usage));
  }
  if (m.manufacturer) parts.push_back(drivers::accept_manufacturer(*m.manufacturer));
  if (m.product) parts.push_back(drivers::accept_product(*m.product));
  return drivers::all_of(std::move(parts));
}

std::vector<std::string> matching_profiles(const ProfileCatalog& catalog,
                                           const drivers::DeviceInfo& device) {
  std::vector<std::string> out;
  for (const auto& p : catalog.profiles) {
    if (acceptor_for(p.match)(device)) out.push_back(p.name);
  }
  return out;
}

std::string match_in_words(const DeviceProfile& profile, const DeviceMatch& match,
                           const std::optional<std::string>& port) {
  std::string s = profile.description.empty() ? "device of profile '" + profile.name + "'"
                                              : profile.description;
  if (match.serial) s += " with serial " + *match.serial;
  if (match.interface) s += " on interface " + std::to_string(*match.interface);
  if (port) s += " at port " + *port;
  switch (match.transport) {
    case Transport::hid: s += " on HID"; break;
    case Transport::usb: s += " on USB"; break;
    case Transport::can:
      s += match.can_interface ? " on CAN interface " + *match.can_interface : " on CAN";
      break;
  }
  return s;
}

}  // namespace demtrack::daemon
