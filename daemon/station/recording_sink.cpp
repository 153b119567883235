#include "daemon/station/recording_sink.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <sstream>
#include <type_traits>
#include <utility>

#include "daemon/station/recording_files.hpp"
#include "devices/text_file.hpp"
#include "drivers/transport.hpp"
#include "sim/recording/recorded_pipeline.hpp"

namespace demtrack::daemon {

namespace {
// The recording thread wakes at least this often to close aged chunks.
constexpr auto kPollWait = std::chrono::milliseconds(20);

std::optional<mcap::Compression> compression_from(const std::string& name) {
  if (name == "none") return mcap::Compression::none;
  if (name == "zstd") return mcap::Compression::zstd;
  if (name == "lz4") return mcap::Compression::lz4;
  return std::nullopt;
}

}  // namespace

std::uint32_t pack_flags(const fusion::JointFlags& f) {
  return static_cast<std::uint32_t>(f.orientation_valid) |
         static_cast<std::uint32_t>(f.orientation_tracked) << 1U |
         static_cast<std::uint32_t>(f.angular_velocity_valid) << 2U |
         static_cast<std::uint32_t>(f.linear_velocity_valid) << 3U |
         static_cast<std::uint32_t>(f.limit_active) << 4U |
         static_cast<std::uint32_t>(f.source) << 8U;
}

mcap::FrameRecord to_frame_record(const fusion::Frame& frame, const skel::Skeleton& skeleton) {
  mcap::FrameRecord r;
  r.t_ns = frame.t_ns;
  r.joints.reserve(skel::kJointCount);
  for (std::size_t j = 0; j < skel::kJointCount; ++j) {
    const fusion::JointState& s = frame.joints[j];
    mcap::JointState out;
    out.name = std::string(skeleton.info(static_cast<skel::JointIndex>(j)).name);
    out.pose = {s.pose.rot.x(), s.pose.rot.y(), s.pose.rot.z(),
                s.pose.lin.x(), s.pose.lin.y(), s.pose.lin.z()};
    out.velocity = {s.twist.ang.x(), s.twist.ang.y(), s.twist.ang.z(),
                    s.twist.lin.x(), s.twist.lin.y(), s.twist.lin.z()};
    out.flags = pack_flags(s.flags);
    r.joints.push_back(std::move(out));
  }
  return r;
}

std::vector<mcap::Transform> frame_transforms(const fusion::Frame& frame,
                                              const skel::Skeleton& skeleton) {
  std::vector<mcap::Transform> out;
  out.reserve(skel::kJointCount);
  for (const skel::JointIndex j : skeleton.kinematic_order()) {
    const auto& info = skeleton.info(j);
    mcap::Transform t;
    t.parent = info.parent == skel::kNoParent ? std::string("world")
                                              : std::string(skeleton.info(info.parent).name);
    t.child = std::string(info.name);
    // The hips' local pose is its world pose (parent: the world frame).
    const dem::DualQuat& pose =
        info.parent == skel::kNoParent ? frame.joints[j].world : frame.joints[j].local;
    t.rotation = pose.real.normalized();
    t.translation_m = dem::translation(pose);
    out.push_back(std::move(t));
  }
  return out;
}

std::vector<mcap::Bone> agent_bones(const fusion::Frame& frame, const skel::Skeleton& skeleton) {
  std::vector<mcap::Bone> out;
  out.reserve(skel::kJointCount);
  for (const skel::JointIndex j : skeleton.kinematic_order()) {
    const auto& info = skeleton.info(j);
    if (info.parent == skel::kNoParent) continue;  // the hips: a joint, no bone to a parent
    mcap::Bone b;
    b.parent = std::string(skeleton.info(info.parent).name);
    b.joint = std::string(info.name);
    b.from_m = dem::translation(frame.joints[info.parent].world);
    b.to_m = dem::translation(frame.joints[j].world);
    out.push_back(std::move(b));
  }
  return out;
}

RecordingSink::RecordingSink(const RecordingOptions& options, const skel::Skeleton& skeleton,
                             std::unique_ptr<mcap::Recorder> recorder)
    : options_(options),
      skeleton_(skeleton),
      recorder_(std::move(recorder)),
      queue_(options.queue_capacity) {
  tf_period_ns_ = options.tf_rate_hz > 0 ? std::llround(1e9 / options.tf_rate_hz) : 0;
  status_.active = true;
  status_.path = options.path;
}

std::unique_ptr<RecordingSink> RecordingSink::open(const RecordingOptions& options,
                                                   const skel::Skeleton& skeleton,
                                                   std::string& error) {
  const auto compression = compression_from(options.compression);
  if (!compression) {
    error = "compression '" + options.compression + "': expected none, zstd or lz4";
    return nullptr;
  }
  mcap::WriterOptions wo;
  wo.profile = "demtrack";
  wo.compression = *compression;
  wo.max_chunk_age_ns = options.max_chunk_age_ns;
  RecordingOptions opened = options;
  std::unique_ptr<mcap::FileOutput> file;
  if (options.replace_existing) {
    file = mcap::FileOutput::open(options.path, error);
    if (!file) return nullptr;
  } else {
    const std::int64_t wall_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                     std::chrono::system_clock::now().time_since_epoch())
                                     .count();
    OpenedRecordingFile f = open_recording_file(
        options.path, options.station.empty() ? station_name() : options.station, wall_ns);
    if (!f.output) {
      error = std::move(f.error);
      return nullptr;
    }
    file = std::move(f.output);
    opened.path = f.path;
  }
  auto recorder = std::make_unique<mcap::Recorder>(
      std::move(file), wo, options.clock.value_or(mcap::ClockMapping::now()));
  if (!recorder->recording()) {
    error = opened.path + ": " + recorder->error().message;
    return nullptr;
  }
  return std::unique_ptr<RecordingSink>(new RecordingSink(opened, skeleton, std::move(recorder)));
}

RecordingSink::~RecordingSink() { close(); }

bool RecordingSink::write_header(const PipelineConfig& config,
                                 const std::map<std::string, std::string>& attached,
                                 const std::map<std::string, std::string>& config_files,
                                 const std::map<std::string, std::string>& calibration_files,
                                 std::int64_t t_ns, std::string& error) {
  // Runs before the thread exists: the recorder is ours alone here.
  for (const PipelineDevice& d : config.devices) {
    mcap::DeviceInfo info;
    auto it = attached.find(d.slot);
    if (it == attached.end()) continue;
    info.device_id = it->second;
    info.transport = d.profile.match.transport;
    info.codec = d.profile.codec;
    info.profile = d.profile.name;
    recorder_->add_device(info);
  }
  std::map<std::string, std::string> profile_texts;
  for (const PipelineDevice& d : config.devices) {
    std::string why;
    if (auto text = read_text_file(d.profile.file, kMaxSettingsFileBytes, why))
      profile_texts[d.profile.name] = std::move(*text);
  }
  if (!sim::record_pipeline(*recorder_, config, attached, profile_texts, t_ns, error)) {
    fail(error);
    return false;
  }
  for (const auto& [name, text] : config_files) {
    recorder_->attach_configuration(name, "application/toml", text, t_ns);
  }
  for (const auto& [name, text] : calibration_files) {
    recorder_->attach_calibration(name, "application/toml", text, t_ns);
  }
  recorder_->add_metadata("demtrack.session",
                          {{"started_ns", std::to_string(t_ns)}, {"writer", "demtrackd"}});
  if (!recorder_->recording()) {
    error = recorder_->error().message;
    fail(error);
    return false;
  }
  thread_ = std::thread([this] { run(); });
  return true;
}

void RecordingSink::fail(const std::string& why) {
  closed_.store(true);  // nothing is queued for a thread that never starts
  std::lock_guard lock(status_mutex_);
  status_.active = false;
  status_.error = why;
}

void RecordingSink::push(Item item) {
  if (closed_.load(std::memory_order_relaxed)) return;
  queue_.push(std::move(item));
}

void RecordingSink::packet(const Packet& p) { push(p); }
void RecordingSink::on_imu(const ImuSample& s) {
  if (options_.record_samples) push(s);
}
void RecordingSink::on_glove(const GloveSample& s) {
  if (options_.record_samples) push(s);
}
void RecordingSink::frame(std::shared_ptr<const fusion::Frame> f) {
  if (options_.record_frames || options_.record_tf) push(std::move(f));
}
void RecordingSink::ground_truth(mcap::FrameRecord truth) { push(TruthItem{std::move(truth)}); }
void RecordingSink::event(std::int64_t t_ns, mcap::EventKind kind, std::string source,
                          std::string message) {
  push(EventItem{t_ns, kind, std::move(source), std::move(message)});
}

void RecordingSink::write(Item& item, std::int64_t now) {
  mcap::Recorder& r = *recorder_;
  if (auto* p = std::get_if<Packet>(&item)) {
    r.record_packet(*p, now);
  } else if (auto* imu = std::get_if<ImuSample>(&item)) {
    r.record_imu(*imu, now);
  } else if (auto* glove = std::get_if<GloveSample>(&item)) {
    r.record_glove(*glove, now);
  } else if (auto* frame = std::get_if<std::shared_ptr<const fusion::Frame>>(&item)) {
    const fusion::Frame& f = **frame;
    if (options_.record_frames) r.record_frame(to_frame_record(f, skeleton_), now);
    if (options_.record_tf && (last_tf_ns_ < 0 || f.t_ns - last_tf_ns_ >= tf_period_ns_)) {
      last_tf_ns_ = f.t_ns;
      const auto tf = frame_transforms(f, skeleton_);
      r.record_transforms(f.t_ns, tf, now);
      const auto bones = agent_bones(f, skeleton_);
      r.record_bones(f.t_ns, bones, now);
      // The hips come first in kinematic order: parent "world".
      if (!tf.empty()) r.record_root_pose(f.t_ns, tf.front(), now);
    }
  } else if (auto* truth = std::get_if<TruthItem>(&item)) {
    r.record_ground_truth(truth->record, now);
  } else if (auto* e = std::get_if<EventItem>(&item)) {
    r.record_event(e->t_ns, e->kind, e->source, e->message, now);
  }
}

std::int64_t RecordingSink::chunk_clock(const Item* item) {
  if (!options_.chunk_age_on_record_time) return drivers::monotonic_ns();
  if (item) {
    const std::int64_t t = std::visit(
        [](const auto& v) -> std::int64_t {
          using T = std::decay_t<decltype(v)>;
          if constexpr (std::is_same_v<T, Packet> || std::is_same_v<T, EventItem>)
            return v.t_ns;
          else if constexpr (std::is_same_v<T, ImuSample> || std::is_same_v<T, GloveSample>)
            return v.host_ns;
          else if constexpr (std::is_same_v<T, TruthItem>)
            return v.record.t_ns;
          else
            return v->t_ns;
        },
        *item);
    latest_record_ns_ = std::max(latest_record_ns_, t);
  }
  return latest_record_ns_;
}

void RecordingSink::run() {
  for (;;) {
    auto item = queue_.pop_for(kPollWait);
    const std::int64_t now = chunk_clock(item ? &*item : nullptr);
    if (item) write(*item, now);
    recorder_->poll(now);
    {
      std::lock_guard lock(status_mutex_);
      status_.bytes = recorder_->writer().bytes_written();
      status_.messages = recorder_->writer().statistics().message_count;
      status_.dropped = recorder_->dropped() + queue_.dropped();
      if (!recorder_->recording() && status_.error.empty()) {
        status_.active = false;
        status_.error = recorder_->error().message.empty() ? "stopped" : recorder_->error().message;
        // Once: a full disk or a FIFO whose reader left (EPIPE) ends the
        // recording, not the daemon; the log says why.
        spdlog::error("recording {}: {}", options_.path, status_.error);
      }
    }
    if (!item && stopping_.load()) return;
  }
}

void RecordingSink::close() {
  if (closed_.exchange(true)) return;
  stopping_.store(true);
  queue_.close();
  if (thread_.joinable()) thread_.join();
  recorder_->close();
  std::lock_guard lock(status_mutex_);
  status_.active = false;
  status_.bytes = recorder_->writer().bytes_written();
  status_.messages = recorder_->writer().statistics().message_count;
  if (!recorder_->error().message.empty() && status_.error.empty()) {
    status_.error = recorder_->error().message;
  }
}

RecordingStatus RecordingSink::status() const {
  std::lock_guard lock(status_mutex_);
  return status_;
}

}  // namespace demtrack::daemon
