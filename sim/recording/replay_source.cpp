#include "sim/recording/replay_source.hpp"

#include <time.h>

#include <algorithm>
#include <limits>
#include <map>

#include "sim/recording/frame_worker.hpp"

namespace demtrack::sim {

namespace {

// Frames that may wait for the assembly worker: 32, 64 and 256 measured
// alike (bench/sim/replay_bench.cpp); a short ring keeps a pause() from
// the frame callback prompt (ReplayOptions::assemble_on_worker).
constexpr std::size_t kWorkerRingFrames = 64;

std::int64_t monotonic_now() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void monotonic_sleep_until(std::int64_t t_ns) {
  if (t_ns <= 0) return;
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(t_ns % 1'000'000'000);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
  }
}

std::string device_id_of(const mcap::Channel& ch) {
  if (const auto it = ch.metadata.find("device_id"); it != ch.metadata.end()) return it->second;
  // "/devices/<id>/packets"
  constexpr std::string_view kPrefix = "/devices/";
  constexpr std::string_view kSuffix = "/packets";
  std::string_view t = ch.topic;
  if (t.starts_with(kPrefix) && t.ends_with(kSuffix) && t.size() > kPrefix.size() + kSuffix.size())
    return std::string(t.substr(kPrefix.size(), t.size() - kPrefix.size() - kSuffix.size()));
  return {};
}

const ReplaySource::FrameCallback kIgnore = [](const fusion::Frame&) {};

}  // namespace

ReplaySource::~ReplaySource() = default;

std::unique_ptr<ReplaySource> ReplaySource::open_file(const std::string& path,
                                                      ReplayOptions options, std::string& error) {
  auto reader = std::make_shared<const mcap::Reader>(mcap::Reader::open_file(path, options.reader));
  if (reader->error_count(mcap::ReadErrorKind::io) > 0) {
    error = path + ": " + reader->first_error();
    return nullptr;
  }
  auto src = open(std::move(reader), std::move(options), error);
  if (!src) error = path + ": " + error;
  return src;
}

std::unique_ptr<ReplaySource> ReplaySource::open(const mcap::Reader& reader, ReplayOptions options,
                                                 std::string& error) {
  return open(std::make_shared<const mcap::Reader>(reader), std::move(options), error);
}

std::unique_ptr<ReplaySource> ReplaySource::open(std::shared_ptr<const mcap::Reader> reader,
                                                 ReplayOptions options, std::string& error) {
  auto recorded = read_pipeline(*reader, error);
  if (!recorded) return nullptr;
  return open(std::move(reader), std::move(*recorded), std::move(options), error);
}

std::unique_ptr<ReplaySource> ReplaySource::open(const mcap::Reader& reader,
                                                 RecordedPipeline config, ReplayOptions options,
                                                 std::string& error) {
  return open(std::make_shared<const mcap::Reader>(reader), std::move(config), std::move(options),
              error);
}

std::unique_ptr<ReplaySource> ReplaySource::open(std::shared_ptr<const mcap::Reader> reader,
                                                 RecordedPipeline config, ReplayOptions options,
                                                 std::string& error) {
  std::unique_ptr<ReplaySource> s(new ReplaySource());
  s->options_ = std::move(options);
  if (!s->options_.now) s->options_.now = monotonic_now;
  if (!s->options_.sleep_until) s->options_.sleep_until = monotonic_sleep_until;
  if (!(s->options_.speed >= 0) || s->options_.speed > 1e9) {
    error = "replay speed must be 0 (as fast as possible) or a positive factor";
    return nullptr;
  }
  s->recorded_ = std::move(config);
  s->reader_ = std::move(reader);
  const mcap::Reader& r = *s->reader_;
  // Log times are wall-clock (format v2) or the monotonic times (v1):
  // the offset turns either back into the recorded CLOCK_MONOTONIC times.
  const auto clock = mcap::read_clock(r, error);
  if (!clock) return nullptr;
  s->clock_offset_ = clock->offset_ns();

  std::map<std::string, std::uint16_t> device_index;
  for (const auto& [id, ch] : r.channels()) {
    if (ch.message_encoding != "demtrack.packet.v1") continue;
    const std::string dev = device_id_of(ch);
    auto it = device_index.find(dev);
    if (it == device_index.end()) {
      if (s->device_ids_.size() >= kCalibration) continue;
      it = device_index.emplace(dev, static_cast<std::uint16_t>(s->device_ids_.size())).first;
      s->device_ids_.push_back(dev);
    }
    if (id >= s->device_of_channel_.size())
      s->device_of_channel_.resize(static_cast<std::size_t>(id) + 1, kNotPacket);
    s->device_of_channel_[id] = it->second;
    s->played_channels_.push_back(id);
    if (const auto n = r.scanned_statistics().channel_message_counts.find(id);
        n != r.scanned_statistics().channel_message_counts.end())
      s->packet_count_ += static_cast<std::size_t>(n->second);
  }

  if (s->options_.calibration_events)
    for (const auto& [id, ch] : r.channels())
      if (ch.topic == "/events") s->played_channels_.push_back(id);
  s->restart();
  if (s->next_) {
    s->has_entries_ = true;
    s->start_ns_ = s->next_->t_ns;
    s->end_ns_ = s->last_entry_time().value_or(s->start_ns_);
  }
  if (!s->build(error)) return nullptr;
  const std::int64_t period = s->pipeline_->config().output_period_ns;
  const std::int64_t span = s->end_ns_ - s->start_ns_;
  s->lap_ns_ = (span / period + 1) * period + period;
  return s;
}

bool ReplaySource::entry_of(const mcap::MessageRef& m, Entry& e, bool count_skips) {
  const auto skip = [&](const std::string& why) {
    if (!count_skips) return;
    if (skipped_++ == 0) {
      first_skip_ = "message " + std::to_string(m.sequence) + " on '" +
                    (m.channel ? m.channel->topic : std::string("?")) + "' (record at offset " +
                    std::to_string(m.record_offset) + "): " + why;
    }
    if (device_of(m.channel_id) != kNotPacket) ++skipped_packets_;
  };
  if (m.log_time > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max() / 2)) {
    skip("log time out of range");
    return false;
  }
  const std::int64_t t = static_cast<std::int64_t>(m.log_time) - clock_offset_;
  if (t < 0 || t > std::numeric_limits<std::int64_t>::max() / 4) {
    skip("log time out of range");
    return false;
  }
  if (const std::uint16_t dev = device_of(m.channel_id); dev != kNotPacket) {
    std::string why;
    std::span<const std::uint8_t> payload;
    Packet& header = decoded_;  // the fields of the packet; its bytes stay where they are
    if (!mcap::decode_packet_view(m.data, header, payload, why)) {
      skip(why);
      return false;
    }
    e = Entry{};
    e.t_ns = t;
    e.seq = header.seq;
    e.payload = payload;
    e.can_id = header.can_id;
    e.device = dev;
    e.transport = static_cast<std::uint8_t>(header.transport);
    e.kind = static_cast<std::uint8_t>(header.kind);
    e.can_flags = header.can_flags;
    e.endpoint = header.endpoint;
    return true;
  }
  if (options_.calibration_events && m.channel && m.channel->topic == "/events") {
    std::string why;
    auto plan = calibration_event_plan(m.channel->message_encoding, m.data, why);
    if (!plan) {
      if (!why.empty()) skip(why);
      return false;
    }
    e = Entry{};
    e.t_ns = t;
    e.device = kCalibration;
    e.plan = std::move(*plan);
    return true;
  }
  return false;
}

void ReplaySource::restart() {
  if (!first_pass_done_) {
    // Counted again from the start: a pass that did not reach the end
    // (a seek) must not count twice.
    calibration_count_ = 0;
    skipped_ = 0;
    skipped_packets_ = 0;
    first_skip_.clear();
  }
  // Only the channels entry_of() plays: chunks of the others (a current
  // recording's derived channels) are not even read.
  stream_ =
      std::make_unique<mcap::MessageStream>(*reader_, mcap::Order::log_time, played_channels_);
  fetch();
}

void ReplaySource::fetch() {
  Entry e;
  while (const mcap::MessageRef* m = stream_->next()) {
    if (!entry_of(*m, e, !first_pass_done_)) continue;
    if (e.device == kCalibration && !first_pass_done_) ++calibration_count_;
    next_ = std::move(e);
    return;
  }
  next_.reset();
  first_pass_done_ = true;
}

std::optional<std::int64_t> ReplaySource::last_entry_time() {
  Entry e;
  const auto last = mcap::last_log_time(
      *reader_, [&](const mcap::MessageRef& m) { return entry_of(m, e, false); });
  if (!last) return std::nullopt;
  return static_cast<std::int64_t>(*last) - clock_offset_;
}

bool ReplaySource::build(std::string& error) {
  pipeline_ = Pipeline::create(recorded_.config, error);
  if (!pipeline_) return false;
  for (const auto& [slot, id] : recorded_.attached) {
    if (auto why = pipeline_->attach(slot, id)) {
      error = "slot '" + slot + "': " + *why;
      pipeline_.reset();
      return false;
    }
  }
  finished_ = false;
  pushed_ = false;
  return true;
}

void ReplaySource::play(const Entry& e, const FrameCallback& on_frame) {
  const std::int64_t t = e.t_ns + shift();
  if (e.device == kCalibration) {
    pipeline_->start_calibration(*e.plan, t);
    return;
  }
  scratch_.device_id = device_ids_[e.device];
  scratch_.transport = static_cast<Transport>(e.transport);
  scratch_.kind = static_cast<PacketKind>(e.kind);
  scratch_.t_ns = t;
  scratch_.seq = e.seq;
  scratch_.can_id = e.can_id;
  scratch_.can_flags = e.can_flags;
  scratch_.endpoint = e.endpoint;
  scratch_.bytes.assign(e.payload.begin(), e.payload.end());
  pipeline_->push(scratch_, on_frame);
  pushed_ = true;
}

void ReplaySource::finish(const FrameCallback& on_frame) {
  if (pushed_) pipeline_->advance_to(end_ns_ + shift(), on_frame);
  finished_ = true;
}

bool ReplaySource::step_packet(const FrameCallback& on_frame) {
  const FrameCallback& cb = on_frame ? on_frame : kIgnore;
  if (!next_) {
    if (!finished_) finish(cb);
    if (!options_.loop || !has_entries_) return false;
    // Next lap: a fresh pipeline, times shifted by one more lap.
    std::string error;
    ++lap_index_;
    if (!build(error)) return false;  // it was built once from the same config
    restart();
    if (!next_) return false;
  }
  play(*next_, cb);
  fetch();  // after play: the entry's bytes are the stream's until it moves on
  if (!next_) finish(cb);
  return true;
}

bool ReplaySource::step_frame(const FrameCallback& on_frame) {
  bool got = false;
  const FrameCallback cb = [&](const fusion::Frame& f) {
    got = true;
    if (on_frame) on_frame(f);
  };
  while (!got) {
    if (!step_packet(cb)) break;
  }
  return got;
}

void ReplaySource::play_until(std::int64_t t_ns, const FrameCallback& frame_cb) {
  const FrameCallback& on_frame = frame_cb ? frame_cb : kIgnore;
  while (next_ && next_->t_ns + shift() <= t_ns) {
    play(*next_, on_frame);
    fetch();
  }
  if (!next_ && !finished_) {
    finish(on_frame);
  } else if (pushed_ && !finished_) {
    pipeline_->advance_to(t_ns, on_frame);
  }
}

std::uint64_t ReplaySource::run(const FrameCallback& on_frame) {
  pause_.store(false);
  std::uint64_t frames = 0;
  const FrameCallback cb = [&](const fusion::Frame& f) {
    ++frames;
    if (on_frame) on_frame(f);
  };
  const double speed = options_.speed;
  std::optional<FrameWorker> worker;
  if (speed <= 0 && !options_.loop && options_.assemble_on_worker) {
    worker.emplace(pipeline_->fuser().assembler(), cb, kWorkerRingFrames);
    pipeline_->set_frame_inputs_receiver(&*worker);
  }
  // Anchor: the next entry's log time plays now.
  std::optional<std::int64_t> anchor_log;
  std::int64_t anchor_wall = 0;
  while (!pause_.load()) {
    const auto t = next_time();
    if (!t) {
      if (!finished_) finish(cb);
      break;
    }
    if (speed > 0) {
      if (!anchor_log) {
        anchor_log = *t;
        anchor_wall = options_.now();
      }
      const double due = static_cast<double>(*t - *anchor_log) / speed;
      const std::int64_t wall = anchor_wall + static_cast<std::int64_t>(due);
      if (options_.now() < wall) options_.sleep_until(wall);
    }
    if (!step_packet(cb)) break;
  }
  if (worker) {
    worker->finish();  // every frame delivered before `frames` is read
    pipeline_->set_frame_inputs_receiver(nullptr);
  }
  return frames;
}

std::optional<std::int64_t> ReplaySource::next_time() const {
  if (next_) return next_->t_ns + shift();
  if (options_.loop && has_entries_) return start_ns_ + shift() + lap_ns_;
  return std::nullopt;
}

bool ReplaySource::at_end() const { return !next_ && !options_.loop; }

void ReplaySource::rewind() {
  std::string error;
  lap_index_ = 0;
  build(error);  // the configuration built before; cannot fail now
  restart();
}

void ReplaySource::seek(std::int64_t t_ns) {
  rewind();
  if (!has_entries_ || t_ns < start_ns_) return;
  play_until(std::min(t_ns, end_ns_), nullptr);
}

}  // namespace demtrack::sim
