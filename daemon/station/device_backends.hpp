// Which device backends (drivers/ hid, usb, can) a live configuration
// needs, and how they are created: the real hidapi/libusb/SocketCAN
// backends, or — injected by tests — anything implementing
// drivers::DeviceBackend (drivers/fake_transport.hpp, umockdev).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "devices/pipeline/pipeline.hpp"
#include "drivers/transport.hpp"

namespace demtrack::daemon {

/// Creates the backend for one transport; nullptr when it is unavailable.
/// Empty = the real backends (make_real_backend()).
using BackendFactory = std::function<std::shared_ptr<drivers::DeviceBackend>(Transport)>;

/// The transports the configured devices use (their profiles' match),
/// each once, in enum order.
std::vector<Transport> needed_transports(const PipelineConfig& config);

/// The real backend: HidBackend (hidapi, hidraw), UsbBackend (libusb, with
/// hotplug) or CanBackend (SocketCAN). nullptr with `error` when it cannot
/// start (e.g. libusb cannot initialise).
std::shared_ptr<drivers::DeviceBackend> make_real_backend(Transport t, std::string& error);

/// One backend per transport in `transports`, shared by every device on
/// it. A transport whose backend cannot be created is left out and named
/// in `problems` (transport → why), so the other devices still run.
std::map<Transport, std::shared_ptr<drivers::DeviceBackend>> create_backends(
    const std::vector<Transport>& transports, const BackendFactory& factory,
    std::map<Transport, std::string>& problems);

}  // namespace demtrack::daemon
