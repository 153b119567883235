// `demtrack devices`: lists the attached HID, USB and CAN devices the
// drivers can see (drivers/ hid, usb and can backends), each with its
// stable id (drivers/device_info.hpp), the profiles that match it
// (daemon/station/profile_match.hpp) and, when its device node cannot be opened
// for reading and writing, what to do about it.
#pragma once

#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "daemon/config/config_profiles.hpp"
#include "daemon/station/permission_hint.hpp"
#include "drivers/device_info.hpp"

namespace CLI {
class App;
}

namespace demtrack::daemon {

/// One row of the listing.
struct ListedDevice {
  drivers::DeviceInfo info;
  std::vector<std::string> profiles;  ///< matching profile names
  std::string node;                   ///< device node checked ("" for CAN)
  /// Why it cannot be opened, e.g. permission_hint()'s "no permission to
  /// open /dev/hidraw3 ...".
  std::optional<std::string> problem;
};

/// access(2)-like probe of a node for read+write: 0 or an errno value.
using AccessProbe = std::function<int(const std::string& node)>;
/// The real probe (access(node, R_OK | W_OK)).
int probe_access(const std::string& node);

/// Matches every device against the catalogue and probes its node,
/// sorted by (transport, id, path) so the listing is stable.
std::vector<ListedDevice> classify_devices(std::vector<drivers::DeviceInfo> devices,
                                           const ProfileCatalog& catalog, const AccessProbe& probe);

struct DevicesOptions {
  std::vector<std::string> profile_dirs;  ///< searched before the built-in profiles
  bool hid = true, usb = true, can = true;
};

/// The listing as text: one block per device; with none, where it looked
/// and what to check next (cabling and `lsusb`/`ip link`, the udev rules
/// and group, the devices the catalogue's profiles describe).
void print_devices(const std::vector<ListedDevice>& devices, const ProfileCatalog& catalog,
                   const DevicesOptions& looked, std::ostream& out);

/// Enumerates the real backends and prints the listing. Exit code 0, or
/// 2 when some device has a permission problem (so scripts notice).
int run_devices_command(const DevicesOptions& options, std::ostream& out, std::ostream& err);

/// Registers `devices` on the `demtrack` app.
void add_devices_command(CLI::App& app, int& exit_code);

}  // namespace demtrack::daemon
