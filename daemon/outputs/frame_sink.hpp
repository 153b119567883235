// Where frames go: VMC/OSC, the native DEM stream, DDS, the recorder.
// A sink never blocks the pipeline thread: SinkRunner gives a sink that may
// wait (disk, DDS) a bounded drop-oldest queue and a thread of its own, so
// a slow or broken output costs frames of that output only (counted),
// never the pipeline; a sink that never waits (non-blocking datagram
// sends) is written on the offering thread, which saves the hand-over to
// another thread (a wake-up, tens to hundreds of µs) from its latency.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "fusion/frame.hpp"

namespace demtrack::daemon {

struct SinkStats {
  std::uint64_t frames = 0;    ///< frames written (after the sink's own decimation)
  std::uint64_t messages = 0;  ///< datagrams / packets / records sent
  std::uint64_t bytes = 0;
  std::uint64_t errors = 0;  ///< failed sends (the sink goes on)
  std::string last_error;    ///< the newest error's text, "" if none
  /// Datagram outputs: sends refused because no receiver listens (not
  /// errors), and whether one was refused within the last
  /// kReceiverWindowFrames frames: the receiver is "not listening".
  std::uint64_t refused = 0;
  bool not_listening = false;
};

/// Frames after the last refused send until a datagram output counts its
/// receiver as listening again (ICMP refusals come for every other send
/// at most, so one clean frame is not yet proof).
inline constexpr std::uint64_t kReceiverWindowFrames = 30;

/// Where the station's calibration plan stands, for outputs whose
/// protocol reports it (VMC's /VMC/Ext/OK).
enum class CalibrationPhase : std::uint8_t {
  running = 0,  ///< a plan is running: the trainee holds its poses
  done,         ///< the plan finished and its result is applied
  failed,       ///< the plan failed: the body waits for another one
};

class FrameSink {
 public:
  virtual ~FrameSink() = default;
  /// Short name for logs and status ("vmc 127.0.0.1:39539").
  virtual std::string name() const = 0;
  /// Called on the sink's thread (or, if never_waits(), the offering
  /// thread), for frames in increasing time, one call at a time. May block
  /// on I/O unless never_waits(). Must not throw.
  virtual void write(const fusion::Frame& frame) = 0;
  /// True when write() only encodes and sends without waiting (datagrams
  /// on a non-blocking socket: a full buffer is a counted failed send).
  /// SinkRunner then calls it inline, with no queue or thread.
  virtual bool never_waits() const { return false; }
  /// Flush buffered output (SIGTERM, SIGHUP, end of replay).
  virtual void flush() {}
  /// The calibration's phase changed; any thread (the pipeline's), so an
  /// output that uses it keeps it atomically. Outputs that do not report
  /// it ignore it.
  virtual void set_calibration_phase(CalibrationPhase /*phase*/) {}
  virtual SinkStats stats() const = 0;
};

}  // namespace demtrack::daemon
