// The VMC output: Performer mode (arm and finger bones to a Marionette
// such as VSeeFace, Warudo or a Unity EVMC4U scene, default
// 127.0.0.1:39539) or Assistant mode (hands only, to a Performer's
// receiving port, default 39540). Frames are decimated to rate_hz on
// frame time; each frame becomes a few OSC bundles < 1400 bytes
// (vmc_encoder.hpp documents messages, coordinates and invalid joints).
#pragma once

#include <atomic>
#include <memory>
#include <mutex>
#include <string>

#include "daemon/outputs/datagram_frame_sender.hpp"
#include "daemon/outputs/datagram_socket.hpp"
#include "daemon/outputs/frame_sink.hpp"
#include "daemon/outputs/output_options.hpp"
#include "daemon/outputs/output_rate.hpp"
#include "daemon/outputs/vmc/vmc_encoder.hpp"

namespace demtrack::daemon {

/// The receiving port VMC uses for `mode`: 39539 (Marionette) for
/// performer, 39540 (Performer) for assistant. VmcOptions defaults to
/// 39539; a config loader that sees mode = assistant and no port uses this.
std::uint16_t default_vmc_port(VmcOptions::Mode mode);

class VmcSink final : public FrameSink {
 public:
  VmcSink(const VmcOptions& options, const skel::Skeleton& skeleton,
          std::unique_ptr<DatagramSocket> socket);
  std::string name() const override { return name_; }
  void write(const fusion::Frame& frame) override;
  /// Non-blocking datagram sends (daemon/outputs/datagram_socket.hpp).
  bool never_waits() const override { return true; }
  SinkStats stats() const override;

  /// What /VMC/Ext/OK reports as the calibration state; any thread. Until
  /// set: calibrated once a frame has a tracked joint, else waiting.
  void set_calibration_state(vmc::CalibrationState s);
  /// The plan's phase as VMC's states: running → calibrating (2), done →
  /// calibrated (3), failed → waiting for calibration (1).
  void set_calibration_phase(CalibrationPhase phase) override;
  /// Bones sent at the T-pose because their joints were invalid (total).
  std::uint64_t neutral_bones() const { return neutral_bones_.load(); }

 private:
  std::string name_;
  skel::Skeleton skeleton_;
  vmc::Encoder encoder_;
  DatagramFrameSender sender_;
  OutputRate rate_;
  bool have_t0_ = false;
  std::int64_t t0_ns_ = 0;
  std::atomic<int> calibration_{-1};  // -1: derive from the frames
  std::atomic<std::uint64_t> neutral_bones_{0};
};

/// The daemon's factory: null and `error` on a bad address or socket error.
std::unique_ptr<FrameSink> make_vmc_sink(const VmcOptions& options, const skel::Skeleton& skeleton,
                                         std::string& error);

}  // namespace demtrack::daemon
