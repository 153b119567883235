// A recording as the station's source (`[source] kind = "replay"`): its
// packets and calibration events go into the station exactly as live
// devices' would, paced by their recorded times against the station's
// clock, so every output, the recording, the status and the terminal view
// work as with hardware — for demonstrations, classroom replays and
// testing a receiver without devices. The station's pipeline is built
// from the recording's own configuration (sim/recording/recorded_pipeline.hpp).
//
// Times: a packet recorded at log time t plays at station time
// start + (t − t₀)/speed (t₀: the first entry's time), and its receive time
// (Packet::t_ns) is that station time, so the pipeline's clock and the
// outputs' ages stay those of the station; the devices' own timestamps in
// the payloads are unchanged (a speed other than 1 plays them faster or
// slower than they say).
//
// Loop: after the last entry each device is detached ("gone", "end of
// the recording") and, one output period after the lap's span, attached
// again for the next lap (as an unplug and replug: its decoder and filter
// start fresh); without loop the devices stay gone and the daemon keeps
// producing frames under the degraded-tracking policy.
//
// Memory: constant. The recording is opened streaming (from its summary
// and chunk indexes) and read one message at a time as the replay reaches
// it (mcap::MessageStream); opening reads the first and the last chunks
// (t₀ and the span), each lap reads the file again. packets() is the
// packet channels' message count from the recording's statistics.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "daemon/config/daemon_config.hpp"
#include "daemon/station/station_source.hpp"
#include "sim/recording/recorded_pipeline.hpp"

namespace demtrack::mcap {
class Reader;
class MessageStream;
struct MessageRef;
}  // namespace demtrack::mcap

namespace demtrack::daemon {

/// Why a reader that is not readable() could not be used, for the user:
/// the OS error ("No such file or directory"), or "not an MCAP file (…)"
/// for a file that is something else.
std::string unreadable_recording_reason(const mcap::Reader& reader);

class ReplayStationSource final : public StationSource {
 public:
  /// Opens `replay.file`. nullptr with `error` (naming the file and what is
  /// wrong with it) when it cannot be read as a recording or holds no
  /// pipeline configuration or no packets.
  static std::unique_ptr<ReplayStationSource> open(const ReplayConfig& replay, std::string& error);
  ~ReplayStationSource() override;  ///< stop()
  ReplayStationSource(const ReplayStationSource&) = delete;
  ReplayStationSource& operator=(const ReplayStationSource&) = delete;

  /// The recording's pipeline configuration and start attachments.
  const sim::RecordedPipeline& recorded() const { return recorded_; }
  std::size_t packets() const { return packet_count_; }
  /// Log-time span of one lap (first to last entry), ns.
  std::int64_t span_ns() const { return span_ns_; }
  /// Station time between two laps' starts, ns.
  std::int64_t lap_ns() const { return lap_ns_; }

  /// The station's start (its clock), where the first lap begins; the
  /// realtime start() sets it again.
  void set_start_ns(std::int64_t start_ns) { start_ns_ = start_ns; }

  std::string_view kind() const override { return "replay"; }
  std::vector<std::pair<std::string, std::string>> initial_attachments() const override;
  void start(SourceOutput& out, std::int64_t start_ns) override;
  void stop() override;
  void produce_until(std::int64_t t_ns, SourceOutput& out) override;

 private:
  struct Entry {
    std::int64_t t_ns = 0;  ///< log time − t₀
    std::uint16_t device = 0;
    Packet packet;  ///< device_id empty (device_ids_[device]); calibration: unused
    std::optional<fusion::CalibrationPlan> calibration;
  };

  ReplayStationSource() = default;
  // Station time of `offset_ns` (log time − t₀) in lap `lap`.
  std::int64_t station_time(std::size_t lap, std::int64_t offset_ns) const;
  // Delivers everything due up to station time t_ns (both clocks).
  void deliver_until(std::int64_t t_ns, SourceOutput& out);
  void end_lap(std::int64_t t_ns, SourceOutput& out);
  void run(SourceOutput& out);
  /// The message as an entry (t_ns: log time − clock offset, t₀ not yet
  /// taken off); false when it is not one to play.
  bool entry_of(const mcap::MessageRef& m, Entry& e) const;
  /// A new pass over the file from its start; next_entry_ is its first entry.
  void restart();
  /// next_entry_ = the stream's next entry (t_ns − t₀), or none at the end.
  void fetch();

  std::string file_;
  double speed_ = 1.0;
  bool loop_ = false;
  sim::RecordedPipeline recorded_;
  std::vector<std::string> device_ids_;
  std::vector<std::string> slot_of_device_;     ///< by device index ("" = not attached)
  std::shared_ptr<const mcap::Reader> reader_;  ///< before stream_, which refers to it
  std::unique_ptr<mcap::MessageStream> stream_;
  std::map<std::uint16_t, std::uint16_t> device_of_channel_;  ///< packet channels → device index
  std::int64_t clock_offset_ = 0;                             ///< log time − monotonic time
  std::int64_t t0_ = 0;                                       ///< first entry's monotonic time
  std::optional<Entry> next_entry_;                           ///< the next entry to play
  std::size_t packet_count_ = 0;
  std::int64_t span_ns_ = 0;
  std::int64_t lap_ns_ = 0;

  // Playback state (the source thread's, or the virtual clock's caller's).
  std::int64_t start_ns_ = 0;
  std::size_t lap_ = 0;
  bool lap_ended_ = false;  ///< devices detached, waiting for the next lap
  std::atomic<bool> stopping_{false};
  std::thread thread_;
};

}  // namespace demtrack::daemon
