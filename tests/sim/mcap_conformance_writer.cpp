// Writes MCAP files with our writer plus, next to each, a JSON manifest of
// what was written (schemas, channels, per-channel counts and CRC digests,
// attachments, metadata). tests/sim/mcap-conformance/check.mjs reads each
// file with the reference TypeScript reader (@mcap/core) and checks it
// against the manifest: an implementation we did not write.
//
// Usage: mcap_conformance_writer <output-dir>
//        mcap_conformance_writer --fuzz-corpus <dir>   (regenerates the seed
//        corpus of tests/fuzz/mcap_reader_fuzz: small files of every kind)
// Files: session-{none,zstd,lz4}.mcap (a Recorder session with every
// channel kind), recovered-zstd.mcap (a session cut mid-chunk and rebuilt
// by mcap::recover), each with a .json manifest.
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sim/mcap/mcap_reader.hpp"
#include "sim/mcap/mcap_recover.hpp"
#include "sim/mcap/mcap_writer.hpp"
#include "sim/recording/recording.hpp"

namespace {

using namespace demtrack;
using namespace demtrack::mcap;

// The expectations the reference reader is checked against.
struct Manifest {
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::map<std::uint16_t, std::uint64_t> counts;
  std::map<std::uint16_t, std::uint32_t> digests;  // CRC-32 over data, in sequence order
  std::uint64_t start = 0, end = 0, messages = 0, chunks = 0;
  std::vector<AttachmentIndex> attachments;
  std::vector<Metadata> metadata;
  std::string compression;

  // Times as strings: JavaScript numbers would round them.
  std::string json() const {
    using Json = nlohmann::ordered_json;
    Json j = {{"compression", compression},
              {"messageCount", messages},
              {"chunkCount", chunks},
              {"messageStartTime", std::to_string(start)},
              {"messageEndTime", std::to_string(end)},
              {"schemas", Json::array()},
              {"channels", Json::array()},
              {"attachments", Json::array()},
              {"metadata", Json::array()}};
    for (const auto& sc : schemas)
      j["schemas"].push_back({{"id", sc.id},
                              {"name", sc.name},
                              {"encoding", sc.encoding},
                              {"dataLength", sc.data.size()}});
    for (const auto& c : channels)
      j["channels"].push_back({{"id", c.id},
                               {"topic", c.topic},
                               {"schemaId", c.schema_id},
                               {"messageEncoding", c.message_encoding},
                               {"metadata", c.metadata},
                               {"count", counts.count(c.id) ? counts.at(c.id) : 0},
                               {"digest", digests.count(c.id) ? digests.at(c.id) : 0}});
    for (const auto& a : attachments)
      j["attachments"].push_back(
          {{"name", a.name}, {"mediaType", a.media_type}, {"size", a.data_size}});
    for (const auto& x : metadata)
      j["metadata"].push_back({{"name", x.name}, {"metadata", x.metadata}});
    return j.dump(2) + "\n";
  }
};

// Expectations from our reader over a file we wrote.
Manifest manifest_of(const Reader& r, const std::string& compression) {
  Manifest m;
  m.compression = compression;
  for (const auto& [id, s] : r.schemas()) m.schemas.push_back(s);
  for (const auto& [id, c] : r.channels()) m.channels.push_back(c);
  r.for_each_message(Order::file, [&](const MessageRef& msg) {
    ++m.counts[msg.channel_id];
    m.digests[msg.channel_id] = crc32(m.digests[msg.channel_id], msg.data.data(), msg.data.size());
    return true;
  });
  const auto& st = r.scanned_statistics();
  m.messages = st.message_count;
  m.start = st.message_start_time;
  m.end = st.message_end_time;
  m.chunks = r.chunks().size();
  for (const auto& a : r.attachments())
    m.attachments.push_back({a.offset, a.length, a.attachment.log_time, a.attachment.create_time,
                             a.attachment.data.size(), a.attachment.name, a.attachment.media_type});
  for (const auto& x : r.metadata()) m.metadata.push_back(x.metadata);
  return m;
}

// One simulated session: 6 IMUs and 2 gloves at 1 kHz (raw packets and
// decoded samples), output frames, ground truth, /tf and events.
std::vector<std::uint8_t> session(Compression c, Manifest* expect) {
  auto out = std::make_unique<MemoryOutput>();
  MemoryOutput* mem = out.get();
  WriterOptions o;
  o.compression = c;
  o.chunk_size = 64 * 1024;
  Recorder rec(std::move(out), o);
  rec.attach_configuration("demtrackd.toml", "application/toml",
                           "[output]\nvmc = \"127.0.0.1:39539\"\n", 0);
  rec.attach_profile("xsens-dot.toml", "application/toml", "codec = \"xbus\"\nrate_hz = 1000\n", 0);
  rec.attach_calibration("trainee-01.toml", "application/toml", "[offsets]\nwrist = [0, 0, 0, 1]\n",
                         0);
  rec.add_metadata("demtrack.session", {{"trainee", "01"}, {"station", "bay-3"}});
  for (int d = 0; d < 6; ++d)
    rec.add_device({"imu" + std::to_string(d), Transport::usb, "xbus", "xsens-dot"});
  for (int g = 0; g < 2; ++g)
    rec.add_device({"glove" + std::to_string(g), Transport::hid, "5dt-ultra", "5dt-14"});
  rec.record_event(1'000'000'000, EventKind::state, "daemon", "recording started", 1'000'000'000);
  const int ms = 400;
  for (int i = 0; i < ms; ++i) {
    const std::int64_t t = 1'000'000'000 + std::int64_t{i} * 1'000'000;
    for (int d = 0; d < 8; ++d) {
      Packet p;
      p.device_id = d < 6 ? "imu" + std::to_string(d) : "glove" + std::to_string(d - 6);
      p.transport = d < 6 ? Transport::usb : Transport::hid;
      p.kind = d < 6 ? PacketKind::usb_in : PacketKind::hid_input;
      p.endpoint = d < 6 ? 0x81 : 0;
      p.t_ns = t + d * 1000;
      p.seq = static_cast<std::uint64_t>(i);
      p.bytes.resize(d < 6 ? 48 : 40);
      for (std::size_t k = 0; k < p.bytes.size(); ++k)
        p.bytes[k] = static_cast<std::uint8_t>(i * 7 + d * 13 + static_cast<int>(k));
      rec.record_packet(p, t);
      if (d < 6) {
        ImuSample s;
        s.device_id = p.device_id;
        s.host_ns = p.t_ns;
        s.counter = static_cast<std::uint32_t>(i);
        s.gyro = Eigen::Vector3d(0.01 * i, -0.02, 0.03 * d);
        s.accel = Eigen::Vector3d(0, 0, 9.81);
        s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(0.001 * i, Eigen::Vector3d::UnitZ()));
        rec.record_imu(s, t);
      } else {
        GloveSample s;
        s.device_id = p.device_id;
        s.host_ns = p.t_ns;
        s.hand = d == 6 ? Hand::left : Hand::right;
        for (int k = 0; k < 14; ++k) s.set(static_cast<GloveSensor>(k), i + k, (i + k) / 4096.0);
        rec.record_glove(s, t);
      }
    }
    if (i % 10 == 0) {  // 100 Hz output
      FrameRecord f;
      f.t_ns = t;
      for (const char* j : {"torso", "upper_arm_r", "forearm_r", "hand_r"})
        f.joints.push_back({j, {0.1 * i / ms, 0, 0, 0.01, 0, 0}, {0.1, 0, 0, 0, 0, 0}, 3});
      rec.record_frame(f, t);
      rec.record_ground_truth(f, t);
      const Transform tf[] = {
          {"world", "torso", Eigen::Vector3d(0, 0, 1.2), Eigen::Quaterniond::Identity()},
          {"torso", "upper_arm_r", Eigen::Vector3d(0.2, 0, 0.3),
           Eigen::Quaterniond(Eigen::AngleAxisd(0.002 * i, Eigen::Vector3d::UnitX()))},
          {"upper_arm_r", "forearm_r", Eigen::Vector3d(0.3, 0, 0), Eigen::Quaterniond::Identity()},
          {"forearm_r", "hand_r", Eigen::Vector3d(0.25, 0, 0), Eigen::Quaterniond::Identity()}};
      rec.record_transforms(t, tf, t);
    }
  }
  rec.record_event(1'400'000'000, EventKind::error, "glove1", "bad_checksum \"0x3a\"",
                   1'400'000'000);
  rec.close();
  if (expect != nullptr) {
    // Digests come from our reader (whose round trip tests/sim checks);
    // counts and chunk totals must also agree with the writer's bookkeeping.
    const Reader r = Reader::open(mem->bytes());
    *expect = manifest_of(r, std::string(to_string(c)));
    const Statistics& ws = rec.writer().statistics();
    if (ws.message_count != expect->messages || ws.channel_message_counts != expect->counts ||
        rec.writer().chunk_indexes().size() != expect->chunks) {
      std::fprintf(stderr, "our reader disagrees with our writer's statistics\n");
      std::exit(1);
    }
  }
  return mem->bytes();
}

bool save(const std::string& path, const std::vector<std::uint8_t>& b) {
  std::ofstream f(path, std::ios::binary);
  f.write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
  return static_cast<bool>(f);
}

bool save_text(const std::string& path, const std::string& s) {
  std::ofstream f(path);
  f << s;
  return static_cast<bool>(f);
}

// Small seeds: every record kind, each compression, a cut file.
int fuzz_corpus(const std::string& dir) {
  for (const auto c : {Compression::none, Compression::zstd, Compression::lz4}) {
    MemoryOutput mem;
    WriterOptions o;
    o.compression = c;
    o.chunk_size = 300;
    {
      Writer w(mem, o);
      const auto s = w.add_schema("demtrack.Event", "jsonschema", std::string_view("{}"));
      const auto a = w.add_channel(s, "/events", "json", {{"k", "v"}});
      const auto b = w.add_channel(0, "/raw", "demtrack.packet.v1", {{"device_id", "d"}});
      w.write_metadata({"m", {{"a", "b"}}});
      for (int i = 0; i < 12; ++i) {
        const std::string text = "{\"t_ns\":" + std::to_string(i) + "}";
        const std::vector<std::uint8_t> d(text.begin(), text.end());
        w.write_message(i % 2 ? a : b, static_cast<std::uint32_t>(i),
                        100 - static_cast<std::uint64_t>(i) * 3, 100, d, 0);
        if (i == 5)
          w.write_attachment({1, 2, "config/x.toml", "application/toml", {'a', '=', '1'}});
      }
      w.close();
    }
    const std::string name = c == Compression::none ? "none" : std::string(to_string(c));
    if (!save(dir + "/small-" + name + ".mcap", mem.bytes())) return 1;
    auto cut = mem.bytes();
    cut.resize(cut.size() * 2 / 3);
    if (!save(dir + "/cut-" + name + ".mcap", cut)) return 1;
  }
  MemoryOutput empty;
  {
    Writer w(empty, {});
    w.close();
  }
  if (!save(dir + "/empty.mcap", empty.bytes())) return 1;
  // A short recorder session: packets, samples, frames, /tf, events.
  auto owned = std::make_unique<MemoryOutput>();
  MemoryOutput* mem = owned.get();
  {
    Recorder rec(std::move(owned), {});
    Packet p;
    p.device_id = "imu0";
    p.bytes = {1, 2, 3};
    rec.record_packet(p, 0);
    ImuSample s;
    s.device_id = "imu0";
    s.gyro = Eigen::Vector3d(1, 2, 3);
    s.orientation = Eigen::Quaterniond::Identity();
    rec.record_imu(s, 0);
    GloveSample g;
    g.device_id = "g";
    g.set(GloveSensor::index_near, 1, 0.5);
    rec.record_glove(g, 0);
    rec.record_frame({5, {{"wrist", {}, {}, 1}}}, 0);
    const Transform t[] = {
        {"world", "wrist", Eigen::Vector3d(0, 0, 1), Eigen::Quaterniond::Identity()}};
    rec.record_transforms(5, t, 0);
    rec.record_event(6, EventKind::state, "daemon", "started", 0);
    rec.close();
    if (!save(dir + "/session.mcap", mem->bytes())) return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::string(argv[1]) == "--fuzz-corpus") return fuzz_corpus(argv[2]);
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s <output-dir> | --fuzz-corpus <dir>\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  for (const auto c : {Compression::none, Compression::zstd, Compression::lz4}) {
    Manifest m;
    const auto bytes = session(c, &m);
    const std::string name = c == Compression::none ? "none" : std::string(to_string(c));
    if (!save(dir + "/session-" + name + ".mcap", bytes) ||
        !save_text(dir + "/session-" + name + ".json", m.json())) {
      std::fprintf(stderr, "cannot write into %s\n", dir.c_str());
      return 1;
    }
  }
  // Cut a session in the middle of a chunk, rebuild it, and expect what
  // the cut file's complete chunks hold.
  auto bytes = session(Compression::zstd, nullptr);
  bytes.resize(bytes.size() * 3 / 5);
  const Reader cut = Reader::open(bytes);
  MemoryOutput mem;
  const auto report = recover(cut, mem);
  if (!report.ok || report.messages != cut.scanned_statistics().message_count ||
      report.messages == 0) {
    std::fprintf(stderr, "recover failed: %s\n", report.error.c_str());
    return 1;
  }
  const Manifest m = manifest_of(cut, "zstd");
  if (!save(dir + "/recovered-zstd.mcap", mem.bytes()) ||
      !save_text(dir + "/recovered-zstd.json", m.json()))
    return 1;
  std::printf(
      "wrote session-{none,zstd,lz4} and recovered-zstd (%llu of the cut file's messages) to %s\n",
      static_cast<unsigned long long>(report.messages), dir.c_str());
  return 0;
}
