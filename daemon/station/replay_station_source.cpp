#include "daemon/station/replay_station_source.hpp"

#include <spdlog/spdlog.h>
#include <time.h>

#include <algorithm>
#include <limits>
#include <map>

#include "drivers/transport.hpp"
#include "sim/mcap/mcap_message_stream.hpp"
#include "sim/mcap/mcap_reader.hpp"
#include "sim/recording/recording.hpp"

namespace demtrack::daemon {

namespace {

constexpr std::int64_t kMaxSleepNs = 20'000'000;  // stop() is noticed within this
constexpr std::string_view kPacketEncoding = "demtrack.packet.v1";

std::string device_id_of(const mcap::Channel& ch) {
  if (const auto it = ch.metadata.find("device_id"); it != ch.metadata.end()) return it->second;
  constexpr std::string_view kPrefix = "/devices/";
  constexpr std::string_view kSuffix = "/packets";
  const std::string_view t = ch.topic;
  if (t.starts_with(kPrefix) && t.ends_with(kSuffix) && t.size() > kPrefix.size() + kSuffix.size())
    return std::string(t.substr(kPrefix.size(), t.size() - kPrefix.size() - kSuffix.size()));
  return {};
}

void sleep_until_ns(std::int64_t t_ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(t_ns / 1'000'000'000);
  ts.tv_nsec = static_cast<long>(t_ns % 1'000'000'000);
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
}

}  // namespace

std::string unreadable_recording_reason(const mcap::Reader& reader) {
  if (reader.error_count(mcap::ReadErrorKind::io) > 0) return reader.first_error();
  return "not an MCAP file (" + reader.first_error() + ")";
}

std::unique_ptr<ReplayStationSource> ReplayStationSource::open(const ReplayConfig& replay,
                                                               std::string& error) {
  std::unique_ptr<ReplayStationSource> s(new ReplayStationSource());
  s->file_ = replay.file;
  s->speed_ = replay.speed;
  s->loop_ = replay.loop;
  if (!(s->speed_ > 0)) {
    error = "replay.speed must be > 0 for a replay source (1 = real time)";
    return nullptr;
  }
  // Streaming: opened from the summary, chunks read as the replay reaches
  // them (constant memory at any length).
  mcap::ReaderOptions ro;
  ro.streaming = true;
  s->reader_ = std::make_shared<const mcap::Reader>(mcap::Reader::open_file(replay.file, ro));
  const mcap::Reader& reader = *s->reader_;
  if (!reader.readable()) {
    error = "replay.file " + replay.file + ": " + unreadable_recording_reason(reader);
    return nullptr;
  }
  auto recorded = sim::read_pipeline(reader, error);
  if (!recorded) {
    error = "replay.file " + replay.file + ": " + error;
    return nullptr;
  }
  s->recorded_ = std::move(*recorded);

  std::map<std::string, std::uint16_t> device_index;
  for (const auto& [id, ch] : reader.channels()) {
    if (ch.message_encoding != kPacketEncoding) continue;
    const std::string dev = device_id_of(ch);
    auto it = device_index.find(dev);
    if (it == device_index.end()) {
      it = device_index.emplace(dev, static_cast<std::uint16_t>(s->device_ids_.size())).first;
      s->device_ids_.push_back(dev);
    }
    s->device_of_channel_[id] = it->second;
    if (const auto n = reader.scanned_statistics().channel_message_counts.find(id);
        n != reader.scanned_statistics().channel_message_counts.end())
      s->packet_count_ += static_cast<std::size_t>(n->second);
  }
  s->slot_of_device_.assign(s->device_ids_.size(), "");
  for (const auto& [slot, id] : s->recorded_.attached) {
    if (const auto it = device_index.find(id); it != device_index.end())
      s->slot_of_device_[it->second] = slot;
  }

  // Log times are wall-clock (format v2) or the monotonic times (v1).
  const auto clock = mcap::read_clock(reader, error);
  if (!clock) {
    error = "replay.file " + replay.file + ": " + error;
    return nullptr;
  }
  s->clock_offset_ = clock->offset_ns();
  // The first entry is t₀; the last one (read from the last chunks) ends the span.
  s->restart();
  Entry scratch;
  const auto last = mcap::last_log_time(
      reader, [&](const mcap::MessageRef& m) { return s->entry_of(m, scratch); });
  if (s->packet_count_ == 0 || !s->next_entry_ || !last) {
    error = "replay.file " + replay.file + ": no device packets to replay";
    return nullptr;
  }
  s->t0_ = s->next_entry_->t_ns;
  s->next_entry_->t_ns = 0;
  s->span_ns_ = static_cast<std::int64_t>(*last) - s->clock_offset_ - s->t0_;
  const std::int64_t period = std::max<std::int64_t>(1, s->recorded_.config.output_period_ns);
  s->lap_ns_ = (s->span_ns_ / period + 1) * period + period;
  return s;
}

bool ReplayStationSource::entry_of(const mcap::MessageRef& m, Entry& e) const {
  if (m.log_time > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max() / 2))
    return false;
  const auto t = static_cast<std::int64_t>(m.log_time) - clock_offset_;
  if (t < 0 || t > std::numeric_limits<std::int64_t>::max() / 4) return false;
  e = Entry{};
  e.t_ns = t;
  if (const auto dev = device_of_channel_.find(m.channel_id); dev != device_of_channel_.end()) {
    std::string why;
    auto p = mcap::decode_packet(m.data, std::string(), why);
    if (!p) return false;  // `demtrack info` names damaged messages
    e.device = dev->second;
    e.packet = std::move(*p);
    return true;
  }
  if (m.channel && m.channel->topic == "/events") {
    std::string why;
    e.calibration = sim::calibration_event_plan(m.channel->message_encoding, m.data, why);
    return e.calibration.has_value();
  }
  return false;
}

void ReplayStationSource::restart() {
  stream_ = std::make_unique<mcap::MessageStream>(*reader_, mcap::Order::log_time);
  fetch();
}

void ReplayStationSource::fetch() {
  Entry e;
  while (const mcap::MessageRef* m = stream_->next()) {
    if (!entry_of(*m, e)) continue;
    e.t_ns -= t0_;
    next_entry_ = std::move(e);
    return;
  }
  next_entry_.reset();
}

ReplayStationSource::~ReplayStationSource() { stop(); }

std::vector<std::pair<std::string, std::string>> ReplayStationSource::initial_attachments() const {
  return {recorded_.attached.begin(), recorded_.attached.end()};
}

std::int64_t ReplayStationSource::station_time(std::size_t lap, std::int64_t offset_ns) const {
  const double scaled =
      static_cast<double>(static_cast<std::int64_t>(lap) * lap_ns_ + offset_ns) / speed_;
  return start_ns_ + static_cast<std::int64_t>(scaled);
}

void ReplayStationSource::end_lap(std::int64_t t_ns, SourceOutput& out) {
  // One line per lap, not one per device (the events are still recorded).
  spdlog::info("replay: end of {} (lap {}){}", file_, lap_ + 1,
               loop_ ? "; replaying again" : "; the devices are gone, frames continue");
  for (std::size_t d = 0; d < device_ids_.size(); ++d) {
    if (slot_of_device_[d].empty()) continue;
    SourceEvent e;
    e.slot = slot_of_device_[d];
    e.device_id = device_ids_[d];
    e.state = "gone";
    e.reason = loop_
                   ? "end of the recording (lap " + std::to_string(lap_ + 1) + "); replaying again"
                   : "end of the recording";
    e.t_ns = t_ns;
    e.action = SourceEvent::Action::detach;
    e.logged = true;
    out.event(std::move(e));
  }
  lap_ended_ = true;
}

void ReplayStationSource::deliver_until(std::int64_t t_ns, SourceOutput& out) {
  for (;;) {
    if (lap_ended_) {
      if (!loop_) return;
      const std::int64_t next_lap = station_time(lap_ + 1, 0);
      if (next_lap > t_ns) return;
      ++lap_;
      restart();  // the file from the start again
      lap_ended_ = false;
      spdlog::info("replay: lap {} of {}", lap_ + 1, file_);
      for (std::size_t d = 0; d < device_ids_.size(); ++d) {
        if (slot_of_device_[d].empty()) continue;
        SourceEvent e;
        e.slot = slot_of_device_[d];
        e.device_id = device_ids_[d];
        e.state = "replay";
        e.reason = "lap " + std::to_string(lap_ + 1) + " of " + file_;
        e.t_ns = next_lap;
        e.action = SourceEvent::Action::attach;
        e.logged = true;
        out.event(std::move(e));
      }
    }
    while (next_entry_) {
      Entry& en = *next_entry_;
      const std::int64_t due = station_time(lap_, en.t_ns);
      if (due > t_ns) return;
      if (en.calibration) {
        SourceEvent e;
        e.slot = "calibration";
        e.state = "calibrating";
        e.reason = "recorded calibration (" + en.calibration->name + " plan)";
        e.t_ns = due;
        e.calibration = std::move(*en.calibration);
        out.event(std::move(e));
      } else {
        Packet p = std::move(en.packet);
        p.device_id = device_ids_[en.device];
        p.t_ns = due;
        out.packet(std::move(p));
      }
      fetch();
    }
    end_lap(station_time(lap_, span_ns_), out);
  }
}

void ReplayStationSource::start(SourceOutput& out, std::int64_t start_ns) {
  start_ns_ = start_ns;
  stopping_.store(false);
  thread_ = std::thread([this, &out] { run(out); });
}

void ReplayStationSource::stop() {
  stopping_.store(true);
  if (thread_.joinable()) thread_.join();
}

void ReplayStationSource::produce_until(std::int64_t t_ns, SourceOutput& out) {
  deliver_until(t_ns, out);
}

void ReplayStationSource::run(SourceOutput& out) {
  while (!stopping_.load(std::memory_order_relaxed)) {
    const std::int64_t now = drivers::monotonic_ns();
    deliver_until(now, out);
    // Until the next entry is due (or the next lap starts), in short naps.
    std::int64_t next = now + kMaxSleepNs;
    if (!lap_ended_ && next_entry_) {
      next = std::min(next, station_time(lap_, next_entry_->t_ns));
    } else if (lap_ended_ && loop_) {
      next = std::min(next, station_time(lap_ + 1, 0));
    }
    sleep_until_ns(std::max(next, now));
  }
}

}  // namespace demtrack::daemon
