#include "daemon/outputs/vmc/vmc_sink.hpp"

namespace demtrack::daemon {

std::uint16_t default_vmc_port(VmcOptions::Mode mode) {
  return mode == VmcOptions::Mode::assistant ? 39540 : 39539;
}

VmcSink::VmcSink(const VmcOptions& options, const skel::Skeleton& skeleton,
                 std::unique_ptr<DatagramSocket> socket)
    : name_(std::string(options.mode == VmcOptions::Mode::assistant ? "vmc-assistant " : "vmc ") +
            options.address + ":" + std::to_string(options.port)),
      skeleton_(skeleton),
      encoder_(options.mode, skeleton_),
      sender_(std::move(socket)),
      rate_(options.rate_hz) {}

void VmcSink::set_calibration_state(vmc::CalibrationState s) {
  calibration_.store(static_cast<int>(s));
}

void VmcSink::set_calibration_phase(CalibrationPhase phase) {
  switch (phase) {
    case CalibrationPhase::running:
      set_calibration_state(vmc::CalibrationState::calibrating);
      return;
    case CalibrationPhase::done: set_calibration_state(vmc::CalibrationState::calibrated); return;
    case CalibrationPhase::failed:
      set_calibration_state(vmc::CalibrationState::waiting_for_calibration);
      return;
  }
}

void VmcSink::write(const fusion::Frame& frame) {
  if (!rate_.due(frame.t_ns)) return;
  if (!have_t0_) {
    have_t0_ = true;
    t0_ns_ = frame.t_ns;
  }
  vmc::CalibrationState calibration = vmc::CalibrationState::waiting_for_calibration;
  if (const int set = calibration_.load(); set >= 0) {
    calibration = static_cast<vmc::CalibrationState>(set);
  } else {
    for (const fusion::JointState& j : frame.joints) {
      if (j.flags.orientation_tracked) {
        calibration = vmc::CalibrationState::calibrated;
        break;
      }
    }
  }
  encoder_.encode(frame, static_cast<double>(frame.t_ns - t0_ns_) * 1e-9, calibration);
  neutral_bones_.fetch_add(encoder_.neutral_bones());

  sender_.send_frame(encoder_.datagram_count(),
                     [&](std::size_t i) { return encoder_.datagram(i); });
}

SinkStats VmcSink::stats() const { return sender_.stats(); }

std::unique_ptr<FrameSink> make_vmc_sink(const VmcOptions& options, const skel::Skeleton& skeleton,
                                         std::string& error) {
  auto socket = DatagramSocket::udp(options.address, options.port, error);
  if (!socket) return nullptr;
  return std::make_unique<VmcSink>(options, skeleton, std::move(socket));
}

}  // namespace demtrack::daemon
