// The session recording: raw packets per device (with the device's
// channel metadata), decoded samples, frames (/frames), joint frames
// (/tf, foxglove.FrameTransforms), the Agent's bones (/agent/bones,
// foxglove.SceneUpdate) and root pose (/agent/root_pose,
// foxglove.PoseInFrame) at tf_rate_hz, ground truth, events (/events) and the
// configuration, profiles and calibration as attachments — the layout of
// sim/recording/recording.hpp, with the pipeline configuration of
// sim/recording/recorded_pipeline.hpp so `demtrack replay` needs nothing else.
//
// Threading: every call below is non-blocking and may come from the
// pipeline thread; records go through a bounded drop-oldest queue to the
// recording's own thread, which writes them and polls the Recorder at
// least every 50 ms (chunks close on time even when nothing arrives, so a
// crash loses at most about 100 ms). A write error (a full disk) stops
// the recording only; status() says why.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <variant>
#include <vector>

#include "daemon/status/station_status.hpp"
#include "devices/decoder.hpp"
#include "devices/pipeline/pipeline.hpp"
#include "drivers/bounded_queue.hpp"
#include "fusion/frame.hpp"
#include "sim/recording/recording.hpp"

namespace demtrack::daemon {

struct RecordingOptions {
  /// The .mcap file to write, or a folder for a file per session
  /// (station/recording_files.hpp: an existing file is never truncated,
  /// a taken name gets "-1", "-2", ...).
  std::string path;
  /// A file generated again from its inputs (`demtrack sim`): replace
  /// what is at `path` instead of choosing a new name.
  bool replace_existing = false;
  /// Session file names in a folder: "<station>-<UTC time>.mcap"; "" = the host name.
  std::string station;
  std::string compression = "zstd";  ///< "none", "zstd", "lz4"
  bool record_samples = true;
  bool record_frames = true;
  bool record_tf = true;
  /// /tf at most this often (Foxglove needs no more); 0 = every frame.
  double tf_rate_hz = 30;
  std::size_t queue_capacity = 65536;
  /// Chunks close after this age (ns), bounding what a crash can lose.
  std::int64_t max_chunk_age_ns = 50'000'000;
  /// Chunk age on the records' own times instead of the wall clock: an
  /// offline producer (`demtrack sim`) then writes the same bytes however
  /// fast the machine runs it (same seed, same file). Live sessions keep
  /// the wall clock, so a quiet device still has its chunk closed on time.
  bool chunk_age_on_record_time = false;
  /// Log times = record times + this mapping's offset (the wall clock);
  /// unset: both clocks read when the file opens. A generated file
  /// (`demtrack sim --wall-clock`) sets it to be reproducible.
  std::optional<mcap::ClockMapping> clock;
};

/// The frame as recorded (sim/recording/recording.hpp's frame.v1): joint names from
/// the skeleton, flags packed as bits (0 orientation_valid,
/// 1 orientation_tracked, 2 angular_velocity_valid, 3 linear_velocity_valid,
/// 4 limit_active, 8..15 PoseSource).
mcap::FrameRecord to_frame_record(const fusion::Frame& frame, const skel::Skeleton& skeleton);
std::uint32_t pack_flags(const fusion::JointFlags& flags);

/// Every joint's local pose (child in parent frame) as /tf transforms,
/// frame ids = joint names, the hips under "world".
std::vector<mcap::Transform> frame_transforms(const fusion::Frame& frame,
                                              const skel::Skeleton& skeleton);

/// The Agent's bones in the world frame for /agent/bones: one per joint
/// with a parent, from the parent joint's position to the joint's.
std::vector<mcap::Bone> agent_bones(const fusion::Frame& frame, const skel::Skeleton& skeleton);

class RecordingSink : public SampleSink {
 public:
  /// Opens the file. nullptr with `error` (naming the OS error) when it
  /// cannot be created.
  static std::unique_ptr<RecordingSink> open(const RecordingOptions& options,
                                             const skel::Skeleton& skeleton, std::string& error);
  ~RecordingSink() override;  ///< close()
  RecordingSink(const RecordingSink&) = delete;
  RecordingSink& operator=(const RecordingSink&) = delete;

  /// Before the first packet (caller's thread): the pipeline configuration
  /// (metadata + profile/descriptor attachments), the slot → device id
  /// map, and files to attach: "config/<name>" → text, etc. False with
  /// `error` when it cannot be written: the recording is stopped and
  /// status() says why.
  bool write_header(const PipelineConfig& config,
                    const std::map<std::string, std::string>& attached,
                    const std::map<std::string, std::string>& config_files,
                    const std::map<std::string, std::string>& calibration_files, std::int64_t t_ns,
                    std::string& error);

  void packet(const Packet& p);
  void on_imu(const ImuSample& s) override;
  void on_glove(const GloveSample& s) override;
  void frame(std::shared_ptr<const fusion::Frame> f);
  void ground_truth(mcap::FrameRecord truth);
  void event(std::int64_t t_ns, mcap::EventKind kind, std::string source, std::string message);

  /// Writes what is queued, finishes the file (summary, footer). Idempotent.
  void close();
  RecordingStatus status() const;
  /// The file written (for a folder, the session's file in it).
  const std::string& path() const { return options_.path; }
  /// Records queued and not yet written (an offline producer such as
  /// `demtrack sim` waits on this instead of letting the queue drop).
  std::size_t backlog() const { return queue_.size(); }
  std::size_t capacity() const { return queue_.capacity(); }

 private:
  struct EventItem {
    std::int64_t t_ns;
    mcap::EventKind kind;
    std::string source;
    std::string message;
  };
  struct TruthItem {
    mcap::FrameRecord record;
  };
  using Item = std::variant<Packet, ImuSample, GloveSample, std::shared_ptr<const fusion::Frame>,
                            TruthItem, EventItem>;

  RecordingSink(const RecordingOptions& options, const skel::Skeleton& skeleton,
                std::unique_ptr<mcap::Recorder> recorder);
  void run();
  /// write_header failed: the recording is stopped, status() says why.
  void fail(const std::string& why);
  void write(Item& item, std::int64_t now_ns);
  /// The `now` a chunk's age is measured on for `item` (nullptr: no record).
  std::int64_t chunk_clock(const Item* item);
  void push(Item item);

  RecordingOptions options_;
  skel::Skeleton skeleton_;
  std::unique_ptr<mcap::Recorder> recorder_;  // touched by the thread only once started
  drivers::BoundedQueue<Item> queue_;
  std::atomic<bool> stopping_{false};
  std::atomic<bool> closed_{false};
  std::int64_t last_tf_ns_ = -1;
  std::int64_t latest_record_ns_ = 0;  ///< chunk_age_on_record_time: latest record time
  std::int64_t tf_period_ns_ = 0;
  mutable std::mutex status_mutex_;
  RecordingStatus status_;
  std::thread thread_;
};

}  // namespace demtrack::daemon
