// Replay of a recording through the live pipeline: the raw packet channels
// (/devices/<id>/packets) and the calibration events (/events, source
// "calibration", sim/recording/recorded_pipeline.hpp) in log-time order (ties in
// file order) into a Pipeline built from the recording's own
// configuration, so replay runs the same decode and fusion as live.
//
// Playback control:
//   step_packet()   plays one entry (packet or calibration event);
//   step_frame()    plays entries until at least one frame came out;
//   play_until(t)   plays every entry with log time ≤ t, then emits the
//                   ticks ≤ t;
//   run()           plays paced by `speed` against the caller's clock
//                   (ReplayOptions::now / sleep_until; 0 = as fast as
//                   possible), until the end, or until pause() is called
//                   (from the frame callback or another thread); a later
//                   run() continues without a burst (the clock re-anchors);
//   seek(t)         rebuilds the pipeline from the recording's start and
//                   plays silently (frames not delivered) up to t, exactly
//                   like play_until(t), so what follows a seek is
//                   bit-identical to an uninterrupted replay.
// At the end of the data the pipeline is advanced to the last entry's
// time, so the last frame is the last tick ≤ the last packet.
//
// Loop: after the end, the pipeline is rebuilt and the data plays again
// with every time shifted by lap() (the recording's span rounded up to a
// whole output period, plus one period), so frame times keep increasing
// and each lap's frames equal the first lap's shifted by lap() × k.
//
// Damaged recordings: the reader's errors (kind, byte offset) are in
// reader_errors(); whatever the reader could read (everything before the
// damage, and after it where the reader resynchronised) is played.
// Packets that do not decode as packet.v1 are skipped and counted
// (skipped_messages(), first_skip()).
//
// Memory: constant. The source keeps the reader and pulls one message at
// a time from it (mcap::MessageStream: chunks decompressed when the merge
// by log time reaches them, dropped after their last message; only the
// chunks holding the played channels, which a current recording keeps
// apart from the derived ones, sim/recording/recording.hpp); nothing is
// kept per packet. Opening reads the first and the last chunks (the
// recording's first and last packet times); with a streaming reader
// (mcap::ReaderOptions::streaming) nothing else, so a replay starts at
// once at any length. Each pass (a lap, a seek) reads the file again.
//
// Determinism: the same recording (and the same calls) gives bit-identical
// frames, at any speed and however the calls are split.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "devices/pipeline/pipeline.hpp"
#include "sim/mcap/mcap_message_stream.hpp"
#include "sim/mcap/mcap_reader.hpp"
#include "sim/recording/recorded_pipeline.hpp"

namespace demtrack::sim {

struct ReplayOptions {
  double speed = 1.0;  ///< × real time; 0 = as fast as possible
  bool loop = false;
  /// Start calibration plans at the recorded "calibration" events.
  bool calibration_events = true;
  /// CLOCK_MONOTONIC now, ns (default: clock_gettime). Only run() uses it.
  std::function<std::int64_t()> now;
  /// Sleep until the `now` clock reads `t_ns` (default: clock_nanosleep
  /// TIMER_ABSTIME). Only run() uses it.
  std::function<void(std::int64_t t_ns)> sleep_until;
  mcap::ReaderOptions reader;
  /// With speed 0 and no loop: run() assembles frames on a second thread
  /// (sim/recording/frame_worker.hpp; same frames, on_frame then runs there, and a
  /// pause() from it takes effect after the frames already sampled, at
  /// most the worker's ring of 64, have been delivered).
  bool assemble_on_worker = true;
};

class ReplaySource {
 public:
  using FrameCallback = Pipeline::FrameCallback;

  /// Opens a recording file. nullptr with `error` when the file has no
  /// usable pipeline configuration or the pipeline cannot be built; a
  /// damaged file that still holds its configuration opens (see
  /// reader_errors()).
  static std::unique_ptr<ReplaySource> open_file(const std::string& path, ReplayOptions options,
                                                 std::string& error);
  /// The same on an opened reader (copied: it need not outlive the source).
  static std::unique_ptr<ReplaySource> open(const mcap::Reader& reader, ReplayOptions options,
                                            std::string& error);
  /// The same on a shared reader, kept (not copied).
  static std::unique_ptr<ReplaySource> open(std::shared_ptr<const mcap::Reader> reader,
                                            ReplayOptions options, std::string& error);
  /// With a configuration of the caller's (e.g. another output rate)
  /// instead of the recorded one.
  static std::unique_ptr<ReplaySource> open(const mcap::Reader& reader, RecordedPipeline config,
                                            ReplayOptions options, std::string& error);
  static std::unique_ptr<ReplaySource> open(std::shared_ptr<const mcap::Reader> reader,
                                            RecordedPipeline config, ReplayOptions options,
                                            std::string& error);

  /// Plays one entry; false at the end (after the final advance).
  bool step_packet(const FrameCallback& on_frame);
  /// Plays until at least one frame was delivered or the end; false when
  /// no frame came.
  bool step_frame(const FrameCallback& on_frame);
  /// Plays every entry with log time ≤ t_ns and emits ticks ≤ t_ns.
  void play_until(std::int64_t t_ns, const FrameCallback& on_frame);
  /// Paced playback (see above). Returns the number of frames delivered.
  std::uint64_t run(const FrameCallback& on_frame);
  /// Makes run() return after the entry it is playing. Thread-safe.
  void pause() { pause_.store(true); }
  bool paused() const { return pause_.load(); }
  /// Rebuilds and plays silently up to t_ns (a time of lap 0; clamped to
  /// the recording's range).
  void seek(std::int64_t t_ns);
  /// Back to the start, with a fresh pipeline.
  void rewind();

  /// True when every entry of the current lap was played and the loop is off.
  bool at_end() const;
  /// Log time of the next entry to play (including the lap shift); nullopt at the end.
  std::optional<std::int64_t> next_time() const;

  std::int64_t start_ns() const { return start_ns_; }  ///< first entry's log time
  std::int64_t end_ns() const { return end_ns_; }      ///< last entry's log time
  std::int64_t lap() const { return lap_ns_; }
  std::size_t laps_done() const { return lap_index_; }
  /// Messages on the packet channels (the reader's statistics), less
  /// those found undecodable so far.
  std::size_t packets() const { return packet_count_ - skipped_packets_; }
  /// Calibration events played in the first pass so far (all of them once
  /// a pass reached the end).
  std::size_t calibration_events() const { return calibration_count_; }

  const RecordedPipeline& recorded() const { return recorded_; }
  Pipeline& pipeline() { return *pipeline_; }
  const Pipeline& pipeline() const { return *pipeline_; }

  /// The reader's errors: from opening, and (a streaming reader) from the
  /// chunks played so far.
  const std::vector<mcap::ReadError>& reader_errors() const { return reader_->errors(); }
  std::uint64_t reader_error_count() const { return reader_->error_count(); }
  std::uint64_t skipped_messages() const { return skipped_; }
  const std::string& first_skip() const { return first_skip_; }

  ~ReplaySource();
  ReplaySource(const ReplaySource&) = delete;
  ReplaySource& operator=(const ReplaySource&) = delete;

 private:
  struct Entry {
    std::int64_t t_ns = 0;
    std::uint64_t seq = 0;
    std::span<const std::uint8_t> payload;  ///< valid until the stream moves on
    std::uint32_t can_id = 0;
    std::uint16_t device = 0;  ///< index into device_ids_; kCalibration for events
    std::uint8_t transport = 0;
    std::uint8_t kind = 0;
    std::uint8_t can_flags = 0;
    std::uint8_t endpoint = 0;
    std::optional<fusion::CalibrationPlan> plan;  ///< calibration events
  };
  static constexpr std::uint16_t kCalibration = 0xFFFF;

  ReplaySource() = default;
  bool build(std::string& error);
  /// The message as an entry to play; false (skips counted in the first
  /// pass) when it is none.
  bool entry_of(const mcap::MessageRef& m, Entry& e, bool count_skips);
  /// The stream from the start again; next_ is its first entry.
  void restart();
  /// next_ = the stream's next entry, or none at the end.
  void fetch();
  /// The last entry's log time (reads the last chunks); nullopt without entries.
  std::optional<std::int64_t> last_entry_time();
  void play(const Entry& e, const FrameCallback& on_frame);
  void finish(const FrameCallback& on_frame);
  std::int64_t shift() const { return static_cast<std::int64_t>(lap_index_) * lap_ns_; }

  std::shared_ptr<const mcap::Reader> reader_;  ///< before stream_, which refers to it
  std::unique_ptr<mcap::MessageStream> stream_;
  ReplayOptions options_;
  RecordedPipeline recorded_;
  std::unique_ptr<Pipeline> pipeline_;
  std::optional<Entry> next_;      ///< the next entry to play
  bool has_entries_ = false;       ///< the recording has at least one
  bool first_pass_done_ = false;   ///< a pass reached the end (counts are complete)
  std::int64_t clock_offset_ = 0;  ///< log time - recorded monotonic time
  /// Packet channels: device_of_channel_[channel id] = index into
  /// device_ids_, kNotPacket for the other ids (a lookup per message).
  std::vector<std::uint16_t> device_of_channel_;
  static constexpr std::uint16_t kNotPacket = 0xFFFF;
  std::uint16_t device_of(std::uint16_t channel) const {
    return channel < device_of_channel_.size() ? device_of_channel_[channel] : kNotPacket;
  }
  std::vector<std::uint16_t> played_channels_;  ///< packet and calibration event channels
  std::vector<std::string> device_ids_;
  bool finished_ = false;  ///< final advance of the current lap done
  std::size_t lap_index_ = 0;
  std::int64_t start_ns_ = 0;
  std::int64_t end_ns_ = 0;
  std::int64_t lap_ns_ = 0;
  std::size_t packet_count_ = 0;
  std::size_t calibration_count_ = 0;
  std::size_t skipped_packets_ = 0;
  bool pushed_ = false;  ///< the pipeline saw at least one packet this lap
  std::atomic<bool> pause_{false};
  Packet scratch_;  ///< reused for every push (no per-packet allocation)
  Packet decoded_;  ///< a message's packet fields (its bytes stay in the stream)
  std::uint64_t skipped_ = 0;
  std::string first_skip_;
};

}  // namespace demtrack::sim
