#include "sim/devices/sim_device_xsens_can.hpp"

namespace demtrack::sim {

SimXsensCanDevice::SimXsensCanDevice(MtiCanLayout layout, std::vector<MtiCanMessage> outputs,
                                     std::uint32_t can_base_id, double bitrate)
    : encoder_(std::move(layout), outputs),
      outputs_(std::move(outputs)),
      can_base_id_(can_base_id),
      bitrate_(bitrate > 0 ? bitrate : 250'000) {}

std::string SimXsensCanDevice::emit(ImuSample sample, double sample_t, SimLink& link,
                                    std::vector<Packet>& out, ImuSample* sent) {
  sample.status.raw = kSimMtiCanStatus;
  frames_.clear();
  std::string error = encoder_.encode(sample, frames_);
  if (!error.empty()) return error;
  double bus_time = 0;
  for (Packet& f : frames_) {
    bus_time += (47.0 + 8.0 * static_cast<double>(f.bytes.size())) / bitrate_;
    Packet p = link.make(sample_t, bus_time, std::move(f.bytes));
    const bool extended = (f.can_id & kCanEffFlag) != 0;
    const std::uint32_t mask = extended ? kCanEffMask : kCanSffMask;
    p.can_id = (((f.can_id & mask) + can_base_id_) & mask) | (f.can_id & ~mask);
    p.can_flags = f.can_flags;
    out.push_back(std::move(p));
  }
  if (sent != nullptr) *sent = sample;
  return {};
}

}  // namespace demtrack::sim
