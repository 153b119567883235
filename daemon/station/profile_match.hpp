// Which device profile a discovered device matches: a profile's
// DeviceMatch (plain data, devices/profiles/device_profile.hpp) as a drivers/
// Acceptor. `demtrack devices` and the live source use this same mapping,
// so what the listing says matches is what the daemon attaches.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "daemon/config/config_profiles.hpp"
#include "devices/profiles/device_profile.hpp"
#include "drivers/acceptor.hpp"

namespace demtrack::daemon {

/// The acceptor for a match: transport, vid, any of the pids, serial,
/// interface, HID usage page/usage (each alone or both), manufacturer and
/// product substrings, CAN interface name. CAN id filters apply to frames,
/// not devices, and are not part of it.
drivers::Acceptor acceptor_for(const DeviceMatch& match);

/// What a slot looks for, in words, for its status and log: the
/// profile's description and the narrowing (serial, interface, bus port,
/// CAN interface), then the transport: "5DT Data Glove Ultra 14, right
/// hand with serial A1 on HID".
std::string match_in_words(const DeviceProfile& profile, const DeviceMatch& match,
                           const std::optional<std::string>& port);

/// Names of the catalogue's profiles whose match accepts `device`, in
/// catalogue order.
std::vector<std::string> matching_profiles(const ProfileCatalog& catalog,
                                           const drivers::DeviceInfo& device);

}  // namespace demtrack::daemon
