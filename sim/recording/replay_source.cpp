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
  const mcap::Reader reader = mcap::Reader::open_file(path, options.reader);
  if (reader.error_count(mcap::ReadErrorKind::io) > 0) {
    error = path + ": " + reader.first_error();
    return nullptr;
  }
  auto src = open(reader, std::move(options), error);
  if (!src) error = path + ": " + error;
  return src;
}

std::unique_ptr<ReplaySource> ReplaySource::open(const mcap::Reader& reader, ReplayOptions options,
                                                 std::string& error) {
  auto recorded = read_pipeline(reader, error);
  if (!recorded) return nullptr;
  return open(reader, std::move(*recorded), std::move(options), error);
}

std::unique_ptr<ReplaySource> ReplaySource::open(const mcap::Reader& reader,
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
  s->reader_errors_ = reader.errors();
  s->reader_error_count_ = reader.error_count();
  // Log times are wall-clock (format v2) or the monotonic times (v1):
  // the offset turns either back into the recorded CLOCK_MONOTONIC times.
  const auto clock = mcap::read_clock(reader, error);
  if (!clock) return nullptr;
  const std::int64_t offset = clock->offset_ns();

  std::map<std::uint16_t, std::uint16_t> device_of_channel;  // packet channels
  std::map<std::string, std::uint16_t> device_index;
  for (const auto& [id, ch] : reader.channels()) {
    if (ch.message_encoding != "demtrack.packet.v1") continue;
    const std::string dev = device_id_of(ch);
    auto it = device_index.find(dev);
    if (it == device_index.end()) {
      if (s->device_ids_.size() >= kCalibration) continue;
      it = device_index.emplace(dev, static_cast<std::uint16_t>(s->device_ids_.size())).first;
      s->device_ids_.push_back(dev);
    }
    device_of_channel[id] = it->second;
  }

  const auto skip = [&](const mcap::MessageRef& m, const std::string& why) {
    if (s->skipped_++ == 0) {
      s->first_skip_ = "message " + std::to_string(m.sequence) + " on '" +
                       (m.channel ? m.channel->topic : std::string("?")) + "' (record at offset " +
                       std::to_string(m.record_offset) + "): " + why;
    }
  };
  s->entries_.reserve(static_cast<std::size_t>(reader.scanned_statistics().message_count));
  s->chunks_.resize(reader.chunks().size());
  for (std::size_t i = 0; i < reader.chunks().size(); ++i) s->chunks_[i] = reader.retained_chunk(i);
  Packet header;  // the fields of each packet; its bytes stay where they are
  reader.for_each_message(mcap::Order::log_time, [&](const mcap::MessageRef& m) {
    if (m.log_time > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max() / 2)) {
      skip(m, "log time out of range");
      return true;
    }
    const std::int64_t t = static_cast<std::int64_t>(m.log_time) - offset;
    if (t < 0 || t > std::numeric_limits<std::int64_t>::max() / 4) {
      skip(m, "log time out of range");
      return true;
    }
    if (const auto dev = device_of_channel.find(m.channel_id); dev != device_of_channel.end()) {
      std::string why;
      std::span<const std::uint8_t> payload;
      if (!mcap::decode_packet_view(m.data, header, payload, why)) {
        skip(m, why);
        return true;
      }
      Entry e{};
      const auto* retained = m.in_chunk ? s->chunks_[m.chunk].get() : nullptr;
      if (retained) {
        e.chunk = static_cast<std::uint32_t>(m.chunk);
        e.offset = static_cast<std::uint32_t>(payload.data() - retained->data());
      } else {
        if (s->bytes_.size() + payload.size() > std::numeric_limits<std::uint32_t>::max()) {
          skip(m, "recording too large to replay (4 GiB of packet bytes)");
          return true;
        }
        e.chunk = kCopied;
        e.offset = static_cast<std::uint32_t>(s->bytes_.size());
        s->bytes_.insert(s->bytes_.end(), payload.begin(), payload.end());
      }
      e.t_ns = t;
      e.seq = header.seq;
      e.size = static_cast<std::uint32_t>(payload.size());
      e.can_id = header.can_id;
      e.device = dev->second;
      e.transport = static_cast<std::uint8_t>(header.transport);
      e.kind = static_cast<std::uint8_t>(header.kind);
      e.can_flags = header.can_flags;
      e.endpoint = header.endpoint;
      s->entries_.push_back(e);
      ++s->packet_count_;
      return true;
    }
    if (s->options_.calibration_events && m.channel && m.channel->topic == "/events") {
      std::string why;
      const auto plan = calibration_event_plan(m.channel->message_encoding, m.data, why);
      if (!plan) {
        if (!why.empty()) skip(m, why);
        return true;
      }
      Entry e{};
      e.t_ns = t;
      e.device = kCalibration;
      e.offset = static_cast<std::uint32_t>(s->plans_.size());
      s->plans_.push_back(*plan);
      s->entries_.push_back(e);
      ++s->calibration_count_;
    }
    return true;
  });

  if (!s->entries_.empty()) {
    s->start_ns_ = s->entries_.front().t_ns;
    s->end_ns_ = s->entries_.back().t_ns;
  }
  if (!s->build(error)) return nullptr;
  const std::int64_t period = s->pipeline_->config().output_period_ns;
  const std::int64_t span = s->end_ns_ - s->start_ns_;
  s->lap_ns_ = (span / period + 1) * period + period;
  return s;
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
  next_ = 0;
  finished_ = false;
  pushed_ = false;
  return true;
}

void ReplaySource::play(const Entry& e, const FrameCallback& on_frame) {
  const std::int64_t t = e.t_ns + shift();
  if (e.device == kCalibration) {
    pipeline_->start_calibration(plans_[e.offset], t);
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
  const std::uint8_t* base = e.chunk == kCopied ? bytes_.data() : chunks_[e.chunk]->data();
  scratch_.bytes.assign(base + e.offset, base + e.offset + e.size);
  pipeline_->push(scratch_, on_frame);
  pushed_ = true;
}

void ReplaySource::finish(const FrameCallback& on_frame) {
  if (pushed_) pipeline_->advance_to(end_ns_ + shift(), on_frame);
  finished_ = true;
}

bool ReplaySource::step_packet(const FrameCallback& on_frame) {
  const FrameCallback& cb = on_frame ? on_frame : kIgnore;
  if (next_ >= entries_.size()) {
    if (!finished_) finish(cb);
    if (!options_.loop || entries_.empty()) return false;
    // Next lap: a fresh pipeline, times shifted by one more lap.
    std::string error;
    ++lap_index_;
    if (!build(error)) return false;  // it was built once from the same config
  }
  play(entries_[next_++], cb);
  if (next_ == entries_.size()) finish(cb);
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
  while (next_ < entries_.size() && entries_[next_].t_ns + shift() <= t_ns) {
    play(entries_[next_++], on_frame);
  }
  if (next_ >= entries_.size() && !finished_) {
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
  if (next_ < entries_.size()) return entries_[next_].t_ns + shift();
  if (options_.loop && !entries_.empty()) return entries_.front().t_ns + shift() + lap_ns_;
  return std::nullopt;
}

bool ReplaySource::at_end() const { return next_ >= entries_.size() && !options_.loop; }

void ReplaySource::rewind() {
  std::string error;
  lap_index_ = 0;
  build(error);  // the configuration built before; cannot fail now
}

void ReplaySource::seek(std::int64_t t_ns) {
  rewind();
  if (entries_.empty() || t_ns < start_ns_) return;
  play_until(std::min(t_ns, end_ns_), nullptr);
}

}  // namespace demtrack::sim
