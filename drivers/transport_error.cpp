#include "drivers/transport_error.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <system_error>

namespace demtrack::drivers {

ErrorKind error_kind_from_errno(int err) {
  switch (err) {
    case EACCES:
    case EPERM: return ErrorKind::permission_denied;
    case EBUSY: return ErrorKind::busy;
    case ENOENT:
    case ENODEV:
    case ENXIO:
    case ENETDOWN:
    case ESHUTDOWN: return ErrorKind::missing;
    case EAFNOSUPPORT:
    case EPROTONOSUPPORT:
    case ENOPROTOOPT:
    case EOPNOTSUPP: return ErrorKind::unsupported;
    case EOVERFLOW:
    case ENOBUFS: return ErrorKind::overflow;
    case EINVAL:
    case EMSGSIZE: return ErrorKind::invalid_argument;
    default: return ErrorKind::io;
  }
}

TransportError error_from_errno(int err, std::string_view what, std::string_view udev_hint) {
  TransportError e;
  e.kind = error_kind_from_errno(err);
  e.sys_errno = err;
  e.message.assign(what);
  e.message += ": ";
  e.message += std::generic_category().message(err);
  switch (e.kind) {
    case ErrorKind::permission_denied:
      if (!udev_hint.empty()) {
        e.message += " (no access to the device node; add a udev rule such as ";
        e.message += udev_hint;
        e.message +=
            " to /etc/udev/rules.d/70-demtrack.rules, then run "
            "'udevadm control --reload && udevadm trigger' and replug)";
      } else {
        e.message += " (insufficient permissions; check the udev rules or capabilities)";
      }
      break;
    case ErrorKind::busy:
      e.message +=
          " (another program or a kernel driver holds the device; close it or "
          "allow detaching the kernel driver)";
      break;
    default: break;
  }
  return e;
}

std::string udev_rule_hint(std::string_view subsystem, std::uint16_t vid, std::uint16_t pid) {
  char ids[64];
  std::snprintf(ids, sizeof ids, "ATTRS{idVendor}==\"%04x\", ATTRS{idProduct}==\"%04x\"", vid, pid);
  std::string rule = "SUBSYSTEM==\"";
  rule += subsystem;
  rule += "\", ";
  rule += ids;
  rule += ", MODE=\"0660\", TAG+=\"uaccess\"";
  return rule;
}

}  // namespace demtrack::drivers
