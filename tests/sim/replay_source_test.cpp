// Replay of a recorded session through the pipeline: the recorded
// configuration reads back, replay equals feeding the pipeline directly,
// and seek / step / speed / loop / pause / damaged files behave exactly.
#include "sim/recording/replay_source.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>
#include <functional>

#include "sim/recording/frame_worker.hpp"
#include "sim/recording/recorded_pipeline.hpp"
#include "sim/recording/recording.hpp"
#include "tests/devices/pipeline_station.hpp"

namespace demtrack::sim {
namespace {

// As fast as possible, optionally looping (every other option default).
ReplayOptions fast_options(bool loop = false) {
  ReplayOptions o;
  o.speed = 0;
  o.loop = loop;
  return o;
}

using pipeline_test::Station;

// Every number of a frame, for exact comparison.
struct Digest {
  std::int64_t t_ns = 0;
  std::vector<double> v;
  bool operator==(const Digest&) const = default;
};

Digest digest(const fusion::Frame& f, std::int64_t shift = 0) {
  Digest d;
  d.t_ns = f.t_ns - shift;
  for (const auto& j : f.joints) {
    for (int i = 0; i < 3; ++i) {
      d.v.push_back(j.pose.rot[i]);
      d.v.push_back(j.pose.lin[i]);
      d.v.push_back(j.twist.ang[i]);
      d.v.push_back(j.twist.lin[i]);
    }
    d.v.push_back(static_cast<double>(j.flags.source));
  }
  return d;
}

constexpr std::int64_t kPeriod = 10'000'000;  // 100 Hz output
constexpr std::int64_t kEnd = 1'000'000'000;
constexpr std::int64_t kCalibrationAt = 200'000'000;

struct Session {
  PipelineConfig config;
  std::map<std::string, std::string> attached;
  std::vector<Packet> packets;
  std::vector<std::uint8_t> bytes;  // the MCAP file
};

const Session& session() {
  static const Session s = [] {
    Session out;
    Station st;
    st.imus = 2;
    out.config = st.config();
    out.config.output_period_ns = kPeriod;
    for (int i = 0; i < st.imus; ++i) out.attached[st.imu_slot(i)] = st.imu_device_id(i);
    for (const bool left : {true, false})
      out.attached[Station::glove_slot(left)] = Station::glove_device_id(left);
    out.packets = st.packets(5'000'000, kEnd);
    auto mem = std::make_unique<mcap::MemoryOutput>();
    mcap::MemoryOutput* raw = mem.get();
    mcap::WriterOptions wo;
    wo.chunk_size = std::uint64_t{16} * 1024;  // many chunks, so a cut keeps most of them
    mcap::Recorder rec(std::move(mem), wo);
    std::string error;
    if (!record_pipeline(rec, out.config, out.attached, {}, 0, error))
      throw std::runtime_error(error);
    bool calibrated = false;
    for (const Packet& p : out.packets) {
      if (!calibrated && p.t_ns > kCalibrationAt) {
        rec.record_event(kCalibrationAt, mcap::EventKind::state, kCalibrationEventSource,
                         *calibration_event_message(fusion::CalibrationPlan::standard()), p.t_ns);
        calibrated = true;
      }
      rec.record_packet(p, p.t_ns);
    }
    rec.close();
    out.bytes = raw->bytes();
    return out;
  }();
  return s;
}

std::unique_ptr<ReplaySource> open(std::span<const std::uint8_t> bytes, ReplayOptions o = {}) {
  const mcap::Reader r = mcap::Reader::open(bytes);
  std::string error;
  auto src = ReplaySource::open(r, std::move(o), error);
  EXPECT_TRUE(src) << error;
  return src;
}

std::vector<Digest> play_all(ReplaySource& src) {
  std::vector<Digest> out;
  while (src.step_packet([&](const fusion::Frame& f) { out.push_back(digest(f)); })) {
  }
  return out;
}

// The reference: the same packets pushed straight into a pipeline.
const std::vector<Digest>& direct() {
  static const std::vector<Digest> d = [] {
    const Session& s = session();
    std::string error;
    auto p = Pipeline::create(s.config, error);
    if (!p) throw std::runtime_error(error);
    for (const auto& [slot, id] : s.attached) {
      if (auto e = p->attach(slot, id)) throw std::runtime_error(*e);
    }
    std::vector<Digest> out;
    const auto cb = [&](const fusion::Frame& f) { out.push_back(digest(f)); };
    bool calibrated = false;
    for (const Packet& pk : s.packets) {
      if (!calibrated && pk.t_ns > kCalibrationAt) {
        p->start_calibration(fusion::CalibrationPlan::standard(false), kCalibrationAt);
        calibrated = true;
      }
      p->push(pk, cb);
    }
    p->advance_to(s.packets.back().t_ns, cb);
    return out;
  }();
  return d;
}

TEST(RecordedPipeline, ConfigurationReadsBack) {
  const Session& s = session();
  const mcap::Reader r = mcap::Reader::open(s.bytes);
  ASSERT_TRUE(r.ok()) << r.first_error();
  std::string error;
  const auto rp = read_pipeline(r, error);
  ASSERT_TRUE(rp) << error;
  EXPECT_EQ(rp->attached, s.attached);
  EXPECT_EQ(rp->config.output_period_ns, kPeriod);
  EXPECT_EQ(rp->config.body.height, s.config.body.height);
  EXPECT_EQ(rp->config.degrade.hold_ns, s.config.degrade.hold_ns);
  ASSERT_EQ(rp->config.devices.size(), s.config.devices.size());
  for (std::size_t i = 0; i < s.config.devices.size(); ++i) {
    const auto& a = rp->config.devices[i];
    const auto& b = s.config.devices[i];
    EXPECT_EQ(a.slot, b.slot);
    EXPECT_EQ(a.profile.name, b.profile.name);
    EXPECT_EQ(a.profile.codec, b.profile.codec);
    ASSERT_EQ(a.profile.imus.size(), b.profile.imus.size());
    for (std::size_t k = 0; k < a.profile.imus.size(); ++k) {
      EXPECT_EQ(a.profile.imus[k].segment, b.profile.imus[k].segment);  // override kept
      EXPECT_EQ(a.profile.imus[k].axes.source, b.profile.imus[k].axes.source);
      EXPECT_EQ(a.profile.imus[k].axes.sign, b.profile.imus[k].axes.sign);
    }
  }
}

// The two-axis heading correction is recorded as configured; a recording
// made before the setting existed replays as it was made, without it; a
// value other than true/false is named.
TEST(RecordedPipeline, JointHeadingReadsBackAndIsOffInOlderRecordings) {
  const auto reread = [](const std::function<void(mcap::StringMap&)>& edit,
                         std::string& error) -> std::optional<RecordedPipeline> {
    const mcap::Reader r = mcap::Reader::open(session().bytes);
    mcap::StringMap meta;
    for (const auto& m : r.metadata()) {
      if (m.metadata.name == kPipelineMetadata) meta = m.metadata.metadata;
    }
    edit(meta);
    // The profiles as recorded, then the edited metadata (the newest wins).
    auto mem = std::make_unique<mcap::MemoryOutput>();
    mcap::MemoryOutput* raw = mem.get();
    mcap::Recorder rec(std::move(mem), {});
    if (!record_pipeline(rec, session().config, session().attached, {}, 0, error)) return {};
    rec.add_metadata(kPipelineMetadata, meta);
    rec.close();
    return read_pipeline(mcap::Reader::open(raw->bytes()), error);
  };
  std::string error;
  ASSERT_TRUE(session().config.joint_heading);
  for (const char* v : {"true", "false"}) {
    const auto rp = reread([&](mcap::StringMap& m) { m["joint_heading"] = v; }, error);
    ASSERT_TRUE(rp) << error;
    EXPECT_EQ(rp->config.joint_heading, std::string(v) == "true");
  }
  const auto older = reread([](mcap::StringMap& m) { m.erase("joint_heading"); }, error);
  ASSERT_TRUE(older) << error;
  EXPECT_FALSE(older->config.joint_heading);
  EXPECT_FALSE(reread([](mcap::StringMap& m) { m["joint_heading"] = "1"; }, error));
  EXPECT_EQ(error, "demtrack.pipeline: key 'joint_heading': expected true or false, got '1'");
}

TEST(RecordedPipeline, MissingPieceIsNamed) {
  // A recording without the metadata.
  auto mem = std::make_unique<mcap::MemoryOutput>();
  mcap::MemoryOutput* raw = mem.get();
  mcap::Recorder rec(std::move(mem), {});
  rec.add_metadata(kPipelineMetadata, {{"version", "1"}, {"output_period_ns", "10x"}});
  rec.close();
  const mcap::Reader r = mcap::Reader::open(raw->bytes());
  std::string error;
  EXPECT_FALSE(read_pipeline(r, error));
  EXPECT_EQ(error, "demtrack.pipeline: key 'output_period_ns': expected an integer, got '10x'");
}

TEST(RecordedPipeline, CalibrationEventConvention) {
  std::string error;
  using fusion::CalibrationPlan;
  EXPECT_EQ(calibration_event_message(CalibrationPlan::standard()), "start standard");
  EXPECT_EQ(calibration_event_message(CalibrationPlan::standard(true)),
            "start standard+functional");
  EXPECT_EQ(calibration_event_message(CalibrationPlan::full(true)), "start full+functional");
  // Every named plan reads back as the same steps.
  for (const std::string_view base : CalibrationPlan::base_names()) {
    for (const bool functional : {false, true}) {
      const std::string name = std::string(base) + (functional ? "+functional" : "");
      const auto plan = CalibrationPlan::named(name);
      ASSERT_TRUE(plan) << name;
      EXPECT_EQ(plan->name, name);
      const auto back = parse_calibration_event(*calibration_event_message(*plan), error);
      ASSERT_TRUE(back) << error;
      ASSERT_EQ(back->steps.size(), plan->steps.size()) << name;
      for (std::size_t i = 0; i < plan->steps.size(); ++i) {
        EXPECT_EQ(back->steps[i].kind, plan->steps[i].kind) << name << " step " << i;
        EXPECT_EQ(back->steps[i].duration_s, plan->steps[i].duration_s) << name << " step " << i;
      }
    }
  }
  // A plan built by hand has no name a replay could run again.
  CalibrationPlan custom;
  custom.steps = CalibrationPlan::standard().steps;
  EXPECT_FALSE(calibration_event_message(custom));
  EXPECT_FALSE(parse_calibration_event("start sideways", error));
  EXPECT_EQ(error,
            "calibration event 'start sideways': expected one of 'start standard[+functional]', "
            "'start two-pose[+functional]', 'start full[+functional]'");
  EXPECT_FALSE(parse_calibration_event("start full+functional+functional", error));
}

TEST(ReplaySource, EqualsFeedingThePipelineDirectly) {
  auto src = open(session().bytes, fast_options());
  ASSERT_TRUE(src);
  EXPECT_EQ(src->packets(), session().packets.size());
  const auto frames = play_all(*src);
  EXPECT_EQ(src->calibration_events(), 1U);  // counted as played
  ASSERT_GT(frames.size(), 50U);
  EXPECT_EQ(frames, direct());
  ASSERT_NE(src->pipeline().calibration(), nullptr);
  EXPECT_EQ(src->pipeline().calibration()->start_ns(), kCalibrationAt);
}

TEST(ReplaySource, TwiceIsBitIdentical) {
  auto a = open(session().bytes, fast_options());
  auto b = open(session().bytes, fast_options());
  ASSERT_TRUE(a && b);
  const auto fa = play_all(*a);
  std::vector<Digest> fb;
  b->run([&](const fusion::Frame& f) { fb.push_back(digest(f)); });
  EXPECT_EQ(fa, fb);
}

// run() as fast as possible assembles frames on a second thread: the
// frames must be those of inline assembly, and of the reader keeping no
// decompressed chunk (every chunk decompressed again for iteration).
TEST(ReplaySource, WorkerAssemblyAndChunkRetentionChangeNoBit) {
  ReplayOptions inline_assembly = fast_options();
  inline_assembly.assemble_on_worker = false;
  std::vector<Digest> worker, one_thread, re_decompressed;
  auto a = open(session().bytes, fast_options());
  auto b = open(session().bytes, inline_assembly);
  mcap::ReaderOptions keep_none;
  keep_none.retain_chunk_bytes = 0;
  const mcap::Reader r = mcap::Reader::open(session().bytes, keep_none);
  std::string error;
  auto c = ReplaySource::open(r, fast_options(), error);
  ASSERT_TRUE(a && b && c) << error;
  const std::uint64_t delivered =
      a->run([&](const fusion::Frame& f) { worker.push_back(digest(f)); });
  EXPECT_EQ(delivered, worker.size());
  b->run([&](const fusion::Frame& f) { one_thread.push_back(digest(f)); });
  c->run([&](const fusion::Frame& f) { re_decompressed.push_back(digest(f)); });
  ASSERT_GT(worker.size(), 50U);
  EXPECT_EQ(worker, direct());
  EXPECT_EQ(one_thread, direct());
  EXPECT_EQ(re_decompressed, direct());
}

// The recording tools' reader: no per-message index, opened from the
// summary, chunks decompressed as the replay reaches them. Same frames,
// also after a seek and a second pass.
TEST(ReplaySource, AStreamingReaderChangesNoBit) {
  mcap::ReaderOptions streaming;
  streaming.streaming = true;
  const auto reader =
      std::make_shared<const mcap::Reader>(mcap::Reader::open(session().bytes, streaming));
  ASSERT_TRUE(reader->opened_from_summary());
  std::string error;
  auto src = ReplaySource::open(reader, fast_options(), error);
  ASSERT_TRUE(src) << error;
  EXPECT_EQ(src->packets(), session().packets.size());
  std::vector<Digest> got;
  src->run([&](const fusion::Frame& f) { got.push_back(digest(f)); });
  EXPECT_EQ(got, direct());
  EXPECT_EQ(src->calibration_events(), 1U);
  auto reference = open(session().bytes, fast_options());
  EXPECT_EQ(src->end_ns(), reference->end_ns());
  EXPECT_EQ(src->lap(), reference->lap());
  const std::int64_t half = (src->start_ns() + src->end_ns()) / 2;
  src->seek(half);
  reference->seek(half);
  EXPECT_EQ(play_all(*src), play_all(*reference));
  EXPECT_EQ(reader->error_count(), 0U);
}

// A current recording keeps the derived channels (here frames and /tf, as
// a live station records them) in chunks of their own: a replay plays the
// very frames of a packets-only file and never reads those chunks.
TEST(ReplaySource, DerivedChannelsInTheirOwnChunksAreNotReadAndChangeNoBit) {
  const Session& s = session();
  auto mem = std::make_unique<mcap::MemoryOutput>();
  mcap::MemoryOutput* raw = mem.get();
  mcap::WriterOptions wo;
  wo.chunk_size = std::uint64_t{16} * 1024;
  std::vector<std::uint8_t> bytes;
  {
    mcap::Recorder rec(std::move(mem), wo);
    std::string error;
    ASSERT_TRUE(record_pipeline(rec, s.config, s.attached, {}, 0, error)) << error;
    bool calibrated = false;
    std::int64_t next_frame = 0;
    for (const Packet& p : s.packets) {
      if (!calibrated && p.t_ns > kCalibrationAt) {
        rec.record_event(kCalibrationAt, mcap::EventKind::state, kCalibrationEventSource,
                         *calibration_event_message(fusion::CalibrationPlan::standard()), p.t_ns);
        calibrated = true;
      }
      rec.record_packet(p, p.t_ns);
      if (p.t_ns >= next_frame) {
        // A frame a little behind the packets, as the station writes them.
        const std::int64_t t = std::max<std::int64_t>(0, p.t_ns - 3'000'000);
        rec.record_frame({t, {{"wrist", {0.1, 0, 0, 0, 0, 0}, {}, 1}}}, p.t_ns);
        const mcap::Transform tf[] = {
            {"world", "wrist", Eigen::Vector3d(0, 0, 1), Eigen::Quaterniond::Identity()}};
        rec.record_transforms(t, tf, p.t_ns);
        next_frame = p.t_ns + kPeriod;
      }
    }
    ASSERT_TRUE(rec.close());
    bytes = raw->bytes();  // the recorder owns the output
  }
  mcap::ReaderOptions streaming;
  streaming.streaming = true;
  const auto reader = std::make_shared<const mcap::Reader>(mcap::Reader::open(bytes, streaming));
  ASSERT_TRUE(reader->opened_from_summary());
  std::vector<std::uint16_t> played;
  std::size_t derived_chunks = 0;
  for (const auto& [id, ch] : reader->channels()) {
    if (ch.topic == "/frames" || ch.topic == "/tf") continue;
    played.push_back(id);
  }
  for (const mcap::ChunkInfo& c : reader->chunks()) {
    std::uint64_t played_bits = 0;
    for (const std::uint16_t id : played) played_bits |= mcap::ChunkInfo::channel_bit(id);
    derived_chunks += (c.channel_mask & played_bits) == 0 ? 1 : 0;
  }
  EXPECT_GT(derived_chunks, 0U);  // chunks holding frames and /tf only
  const mcap::MessageStream packets_only(*reader, mcap::Order::log_time, played);
  EXPECT_EQ(packets_only.chunks_to_load() + derived_chunks, reader->chunks().size());
  std::string error;
  auto src = ReplaySource::open(reader, fast_options(), error);
  ASSERT_TRUE(src) << error;
  std::vector<Digest> got;
  src->run([&](const fusion::Frame& f) { got.push_back(digest(f)); });
  EXPECT_EQ(got, direct());
  EXPECT_EQ(src->calibration_events(), 1U);
  EXPECT_EQ(reader->error_count(), 0U) << reader->first_error();
}

// The worker's ring at its smallest: the producer waits on a full ring at
// nearly every tick, and frames still arrive complete and in order.
TEST(FrameWorker, TinyRingDeliversEveryFrameInOrder) {
  const Session& s = session();
  std::string error;
  auto p = Pipeline::create(s.config, error);
  ASSERT_TRUE(p) << error;
  for (const auto& [slot, id] : s.attached) ASSERT_FALSE(p->attach(slot, id).has_value());
  std::vector<Digest> out;
  {
    FrameWorker worker(
        p->fuser().assembler(), [&](const fusion::Frame& f) { out.push_back(digest(f)); }, 1);
    p->set_frame_inputs_receiver(&worker);
    bool calibrated = false;
    for (const Packet& pk : s.packets) {
      if (!calibrated && pk.t_ns > kCalibrationAt) {
        p->start_calibration(fusion::CalibrationPlan::standard(false), kCalibrationAt);
        calibrated = true;
      }
      p->push(pk, {});
    }
    p->advance_to(s.packets.back().t_ns, {});
    worker.finish();
    p->set_frame_inputs_receiver(nullptr);
  }
  EXPECT_EQ(out, direct());
}

TEST(ReplaySource, SeekContinuesExactly) {
  auto src = open(session().bytes, fast_options());
  ASSERT_TRUE(src);
  play_all(*src);                          // play some state in first, seek must discard it
  const std::int64_t t = 700'000'000 + 3;  // between ticks
  src->seek(t);
  const auto rest = play_all(*src);
  const auto& all = direct();
  std::vector<Digest> tail;
  for (const Digest& d : all) {
    if (d.t_ns > t) tail.push_back(d);
  }
  ASSERT_FALSE(tail.empty());
  EXPECT_EQ(rest, tail);
}

TEST(ReplaySource, StepFrameDeliversFramesInOrder) {
  auto src = open(session().bytes, fast_options());
  ASSERT_TRUE(src);
  std::vector<Digest> got;
  std::size_t steps = 0;
  while (src->step_frame([&](const fusion::Frame& f) { got.push_back(digest(f)); })) ++steps;
  EXPECT_EQ(got, direct());
  EXPECT_LE(steps, got.size());
  EXPECT_GT(steps, got.size() / 2);  // mostly one frame per step at 100 Hz
  EXPECT_TRUE(src->at_end());
}

TEST(ReplaySource, SpeedPacesAgainstTheCallersClock) {
  std::int64_t now = 1'000'000;
  std::vector<std::int64_t> sleeps;
  ReplayOptions o;
  o.speed = 4;
  o.now = [&] { return now; };
  o.sleep_until = [&](std::int64_t t) {
    sleeps.push_back(t);
    now = t;
  };
  auto src = open(session().bytes, o);
  ASSERT_TRUE(src);
  const auto frames = src->run({});
  EXPECT_EQ(frames, direct().size());
  const std::int64_t span = src->end_ns() - src->start_ns();
  // The last entry plays at start + span / 4 (to within the rounding).
  EXPECT_NEAR(static_cast<double>(now - 1'000'000), static_cast<double>(span) / 4.0, 2.0);
  EXPECT_TRUE(std::is_sorted(sleeps.begin(), sleeps.end()));
}

TEST(ReplaySource, PauseFromTheCallbackAndResume) {
  auto src = open(session().bytes, fast_options());
  ASSERT_TRUE(src);
  std::vector<Digest> got;
  src->run([&](const fusion::Frame& f) {
    got.push_back(digest(f));
    if (got.size() == 20) src->pause();
  });
  EXPECT_TRUE(src->paused());
  EXPECT_GE(got.size(), 20U);
  EXPECT_LT(got.size(), direct().size());
  src->run([&](const fusion::Frame& f) { got.push_back(digest(f)); });
  EXPECT_EQ(got, direct());
}

TEST(ReplaySource, LoopShiftsEachLapByLap) {
  auto src = open(session().bytes, fast_options(true));
  ASSERT_TRUE(src);
  const auto& ref = direct();
  std::vector<Digest> lap1;
  while (lap1.size() < 10) {
    ASSERT_TRUE(src->step_packet([&](const fusion::Frame& f) {
      if (f.t_ns >= src->start_ns() + src->lap()) lap1.push_back(digest(f, src->lap()));
    }));
  }
  EXPECT_EQ(src->laps_done(), 1U);
  EXPECT_EQ(src->lap() % kPeriod, 0);
  ASSERT_GE(lap1.size(), 10U);
  for (std::size_t i = 0; i < 10; ++i) EXPECT_EQ(lap1[i], ref[i]) << i;
}

TEST(ReplaySource, TruncatedRecordingPlaysUpToTheDamage) {
  const auto& full = session().bytes;
  const std::vector<std::uint8_t> cut(full.begin(), full.begin() + full.size() * 6 / 10);
  auto src = open(cut, fast_options());
  ASSERT_TRUE(src);
  ASSERT_FALSE(src->reader_errors().empty());
  EXPECT_EQ(src->reader_errors().front().kind, mcap::ReadErrorKind::truncated);
  EXPECT_GT(src->reader_errors().front().offset, 0U);
  EXPECT_LT(src->reader_errors().front().offset, cut.size());
  EXPECT_LT(src->packets(), session().packets.size());
  EXPECT_GT(src->packets(), session().packets.size() / 3);
  const auto frames = play_all(*src);
  ASSERT_FALSE(frames.empty());
  const auto& ref = direct();
  ASSERT_LT(frames.size(), ref.size());
  // Every frame but the last (which saw only part of its tick's packets
  // perhaps) equals the full replay's.
  for (std::size_t i = 0; i + 1 < frames.size(); ++i) ASSERT_EQ(frames[i], ref[i]) << i;
}

TEST(ReplaySource, GarbageIsAClearError) {
  std::vector<std::uint8_t> junk(300, 0x5a);
  const mcap::Reader r = mcap::Reader::open(junk);
  std::string error;
  EXPECT_FALSE(ReplaySource::open(r, {}, error));
  EXPECT_EQ(error, "no 'demtrack.pipeline' metadata in the recording");
  EXPECT_FALSE(ReplaySource::open_file("/nonexistent/x.mcap", {}, error));
  EXPECT_NE(error.find("/nonexistent/x.mcap"), std::string::npos);
}

}  // namespace
}  // namespace demtrack::sim
