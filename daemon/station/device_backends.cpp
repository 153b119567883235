#include "daemon/station/device_backends.hpp"

#include <algorithm>

#include "drivers/can_transport.hpp"
#include "drivers/hid_transport.hpp"
#include "drivers/usb_transport.hpp"

namespace demtrack::daemon {

std::vector<Transport> needed_transports(const PipelineConfig& config) {
  std::vector<Transport> out;
  for (const auto& d : config.devices) {
    if (std::find(out.begin(), out.end(), d.profile.match.transport) == out.end())
      out.push_back(d.profile.match.transport);
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::shared_ptr<drivers::DeviceBackend> make_real_backend(Transport t, std::string& error) {
  switch (t) {
    case Transport::hid: return std::make_shared<drivers::HidBackend>();
    case Transport::usb: {
      auto usb = drivers::UsbBackend::create();
      if (!usb->ok()) {
        error = "libusb unavailable" +
                (usb->init_error() ? ": " + usb->init_error()->message : std::string());
        return nullptr;
      }
      return usb;
    }
    case Transport::can: return std::make_shared<drivers::CanBackend>();
  }
  error = "unknown transport";
  return nullptr;
}

std::map<Transport, std::shared_ptr<drivers::DeviceBackend>> create_backends(
    const std::vector<Transport>& transports, const BackendFactory& factory,
    std::map<Transport, std::string>& problems) {
  std::map<Transport, std::shared_ptr<drivers::DeviceBackend>> out;
  for (const Transport t : transports) {
    std::string error;
    auto backend = factory ? factory(t) : make_real_backend(t, error);
    if (!backend) {
      problems[t] = error.empty() ? std::string(to_string(t)) + " backend unavailable" : error;
      continue;
    }
    out[t] = std::move(backend);
  }
  return out;
}

}  // namespace demtrack::daemon
