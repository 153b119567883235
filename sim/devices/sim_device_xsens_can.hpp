// A simulated Xsens MTi-680 on CAN: each sample as the MTi's frames, one
// per configured output (devices/dbc/mti_can_decoder.hpp MtiCanEncoder; the
// group the xsens-mti680-can profile names), SampleTime first. The frames
// of one sample go out back to back: frame k is received when its
// transmission ends (bus time of an 11-bit data frame ≈ 47 + 8·DLC bits,
// bit stuffing ignored), plus the link latency.
//
// can_base_id shifts every frame's 11-bit id (a second MTi on the bus);
// the decoding profile then needs a DBC with those ids.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "devices/dbc/mti_can_decoder.hpp"
#include "sim/devices/sim_device_link.hpp"

namespace demtrack::sim {

/// StatusWord the simulated MTi sends: self-test OK, orientation valid.
inline constexpr std::uint32_t kSimMtiCanStatus = 0x3;

class SimXsensCanDevice {
 public:
  SimXsensCanDevice(MtiCanLayout layout, std::vector<MtiCanMessage> outputs,
                    std::uint32_t can_base_id = 0, double bitrate = 250'000);

  /// Appends the sample's frames to `out`, timed from motion time
  /// `sample_t` by `link`. Empty string on success, else why (nothing
  /// appended). Magnetic field is sent as given (the DBC's unit is a.u.).
  std::string emit(ImuSample sample, double sample_t, SimLink& link, std::vector<Packet>& out,
                   ImuSample* sent = nullptr);

  const std::vector<MtiCanMessage>& outputs() const { return outputs_; }

 private:
  MtiCanEncoder encoder_;
  std::vector<MtiCanMessage> outputs_;
  std::uint32_t can_base_id_;
  double bitrate_;
  std::vector<Packet> frames_;
};

}  // namespace demtrack::sim
