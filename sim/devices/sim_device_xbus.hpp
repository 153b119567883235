// A simulated Xsens MTi on direct USB: its samples as Xbus MTData2
// messages (devices/xbus/xbus_config.hpp DeviceResponder, in measurement mode
// with a stored output configuration — the one the xsens-mti-usb profile
// asks for) carried in USB bulk IN transfers. A message usually fits one
// transfer; a seeded fraction is split in two (the device's FIFO flushed
// mid-message), the second part arriving a little later, as the decoder's
// reassembler must handle.
//
// Units on the wire: rad/s, m/s², magnetic field in a.u. (µT divided by
// the earth field's magnitude, which is what the MTi's calibrated
// magnetometer reports), SampleTimeFine in 100 µs ticks of the device clock.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "devices/xbus/xbus_config.hpp"
#include "sim/devices/sim_device_link.hpp"
#include "sim/motion/rng.hpp"

namespace demtrack::sim {

struct XbusTransferOptions {
  double split_fraction = 0.25;       ///< messages split across two transfers
  double split_delay_min_s = 0.1e-3;  ///< the second part follows after this …
  double split_delay_max_s = 0.5e-3;  ///< … to this (s)
  std::uint8_t endpoint = 0x81;       ///< bulk IN endpoint address
};

/// StatusWord the simulated MTi sends: self-test OK, orientation valid.
inline constexpr std::uint32_t kSimXbusStatus = 0x3;

class SimXbusDevice {
 public:
  /// `earth_field_ut`: |earth field| (µT), the magnetometer's unit.
  SimXbusDevice(xbus::OutputConfiguration stored, double earth_field_ut, std::uint64_t seed,
                XbusTransferOptions options = {});

  /// Appends the transfer(s) carrying `sample` (mag in µT) to `out`,
  /// timed from motion time `sample_t` by `link`. Empty string on
  /// success, else why the sample could not be encoded (nothing appended).
  /// `sent`, when given, receives the sample as encoded (mag in a.u.).
  std::string emit(ImuSample sample, double sample_t, SimLink& link, std::vector<Packet>& out,
                   ImuSample* sent = nullptr);

  const xbus::DeviceResponder& responder() const { return responder_; }
  /// The device side of the start sequence: host commands go here (Reset
  /// is answered with ResetAck and WakeUp, in the real MTi's order).
  xbus::DeviceResponder& responder() { return responder_; }

 private:
  xbus::DeviceResponder responder_;
  double earth_field_ut_;
  Rng rng_;
  XbusTransferOptions options_;
  std::vector<std::uint8_t> bytes_;
};

}  // namespace demtrack::sim
