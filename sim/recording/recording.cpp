#include "sim/recording/recording.hpp"

#include <time.h>

#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>

#include "sim/mcap/mcap_bytes.hpp"

namespace demtrack::mcap {

using bytes::In;
using bytes::Out;
using View = std::span<const std::uint8_t>;

namespace {

constexpr std::uint8_t kVersion = 1;

// The packet channel's schema text: its layout of recording.hpp, for a
// human reading the file without our source.
constexpr std::string_view kPacketLayout =
    "demtrack.packet.v1 (little-endian): u8 version=1, u8 transport (0 hid, 1 usb, 2 can), u8 kind "
    "(drivers/packet.hpp PacketKind), u8 can_flags, u8 endpoint, u8[3] zero, i64 t_ns "
    "(CLOCK_MONOTONIC), "
    "u64 seq, u32 can_id, u32 n, u8[n] bytes. device_id, transport and codec: channel metadata.";
bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }
bool finite(const Eigen::Quaterniond& q) { return q.coeffs().allFinite(); }

void put(Out& o, const Eigen::Vector3d& v) {
  o.f64(v.x());
  o.f64(v.y());
  o.f64(v.z());
}
void put(Out& o, const Eigen::Quaterniond& q) {
  o.f64(q.x());
  o.f64(q.y());
  o.f64(q.z());
  o.f64(q.w());
}
bool get(In& in, Eigen::Vector3d& v) { return in.f64(v.x()) && in.f64(v.y()) && in.f64(v.z()); }
bool get(In& in, Eigen::Quaterniond& q) {
  double x = 0, y = 0, z = 0, w = 0;
  if (!(in.f64(x) && in.f64(y) && in.f64(z) && in.f64(w))) return false;
  q = Eigen::Quaterniond(w, x, y, z);
  return true;
}

}  // namespace

// ------------------------------------------------------------ packet.v1

std::vector<std::uint8_t> encode_packet(const Packet& p) {
  std::vector<std::uint8_t> b;
  b.reserve(32 + p.bytes.size());
  Out o(b);
  o.u8(kVersion);
  o.u8(static_cast<std::uint8_t>(p.transport));
  o.u8(static_cast<std::uint8_t>(p.kind));
  o.u8(p.can_flags);
  o.u8(p.endpoint);
  o.u8(0);
  o.u8(0);
  o.u8(0);
  o.i64(p.t_ns);
  o.u64(p.seq);
  o.u32(p.can_id);
  o.u32(static_cast<std::uint32_t>(p.bytes.size()));
  o.raw(p.bytes);
  return b;
}

bool decode_packet_view(View data, Packet& p, View& payload, std::string& error) {
  // The fixed 32-byte header read in place, one load per field (every
  // replayed packet comes through here): version, transport, kind,
  // can_flags, endpoint u8, 3 bytes padding, t_ns i64, seq u64, can_id
  // u32, payload length u32, all little-endian.
  constexpr std::size_t kHeader = 32;
  if (data.size() < kHeader) {
    error = "packet.v1: " + std::to_string(data.size()) + " bytes, shorter than its 32-byte header";
    return false;
  }
  const auto le = [&](std::size_t at, std::size_t n) {
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i) v |= static_cast<std::uint64_t>(data[at + i]) << (8 * i);
    return v;
  };
  const std::uint8_t version = data[0], transport = data[1], kind = data[2];
  p.can_flags = data[3];
  p.endpoint = data[4];
  p.t_ns = static_cast<std::int64_t>(le(8, 8));
  p.seq = le(16, 8);
  p.can_id = static_cast<std::uint32_t>(le(24, 4));
  const auto n = static_cast<std::uint32_t>(le(28, 4));
  if (version != kVersion) {
    error = "packet.v1: version " + std::to_string(version) + ", expected 1";
    return false;
  }
  if (transport > static_cast<std::uint8_t>(Transport::can) ||
      kind > static_cast<std::uint8_t>(PacketKind::can_error)) {
    error = "packet.v1: transport " + std::to_string(transport) + " or kind " +
            std::to_string(kind) + " out of range";
    return false;
  }
  if (data.size() - kHeader != n) {
    error = "packet.v1: declares " + std::to_string(n) + " payload bytes, holds " +
            std::to_string(data.size() - kHeader);
    return false;
  }
  payload = data.subspan(kHeader);
  p.transport = static_cast<Transport>(transport);
  p.kind = static_cast<PacketKind>(kind);
  return true;
}

std::optional<Packet> decode_packet(View data, std::string device_id, std::string& error) {
  Packet p;
  p.device_id = std::move(device_id);
  View payload;
  if (!decode_packet_view(data, p, payload, error)) return std::nullopt;
  p.bytes.assign(payload.begin(), payload.end());
  return p;
}

// ------------------------------------------------------------ imu_sample.v1

std::vector<std::uint8_t> encode_imu_sample_v1(const ImuSample& s) {
  std::vector<std::uint8_t> b;
  b.reserve(160);
  Out o(b);
  std::uint16_t present = 0;
  present |= s.device_ns ? 1U << 0 : 0U;
  present |= s.counter ? 1U << 1 : 0U;
  present |= s.gyro ? 1U << 2 : 0U;
  present |= s.accel ? 1U << 3 : 0U;
  present |= s.free_accel ? 1U << 4 : 0U;
  present |= s.mag ? 1U << 5 : 0U;
  present |= s.orientation ? 1U << 6 : 0U;
  present |= s.delta_q ? 1U << 7 : 0U;
  present |= s.delta_v ? 1U << 8 : 0U;
  o.u8(kVersion);
  o.u8(s.sensor);
  o.u16(present);
  o.u8(static_cast<std::uint8_t>(s.mag_unit));
  o.u8(static_cast<std::uint8_t>(s.frame));
  o.u8(static_cast<std::uint8_t>(
      (s.status.orientation_valid ? 1 : 0) | (s.status.clipping_acc ? 2 : 0) |
      (s.status.clipping_gyro ? 4 : 0) | (s.status.clipping_mag ? 8 : 0)));
  o.u8(0);
  o.u32(s.status.raw);
  o.i64(s.host_ns);
  if (s.device_ns) o.i64(*s.device_ns);
  if (s.counter) o.u32(*s.counter);
  if (s.gyro) put(o, *s.gyro);
  if (s.accel) put(o, *s.accel);
  if (s.free_accel) put(o, *s.free_accel);
  if (s.mag) put(o, *s.mag);
  if (s.orientation) put(o, *s.orientation);
  if (s.delta_q) put(o, *s.delta_q);
  if (s.delta_v) put(o, *s.delta_v);
  return b;
}

std::optional<ImuSample> decode_imu_sample_v1(View data, std::string device_id,
                                              std::string& error) {
  In in(data);
  ImuSample s;
  s.device_id = std::move(device_id);
  std::uint8_t version = 0, mag_unit = 0, frame = 0, status = 0, pad = 0;
  std::uint16_t present = 0;
  if (!(in.u8(version) && in.u8(s.sensor) && in.u16(present) && in.u8(mag_unit) && in.u8(frame) &&
        in.u8(status) && in.u8(pad) && in.u32(s.status.raw) && in.i64(s.host_ns))) {
    error = "imu_sample.v1: shorter than its 20-byte header";
    return std::nullopt;
  }
  if (version != kVersion || mag_unit > 1 || frame > 2 || present >= (1U << 9)) {
    error = "imu_sample.v1: bad version, mag_unit, frame or presence bits";
    return std::nullopt;
  }
  s.mag_unit = static_cast<MagUnit>(mag_unit);
  s.frame = static_cast<EarthFrame>(frame);
  s.status.orientation_valid = (status & 1) != 0;
  s.status.clipping_acc = (status & 2) != 0;
  s.status.clipping_gyro = (status & 4) != 0;
  s.status.clipping_mag = (status & 8) != 0;
  bool ok = true;
  auto vec = [&](unsigned bit, std::optional<Eigen::Vector3d>& v) {
    if (ok && (present & (1U << bit)) != 0) {
      Eigen::Vector3d x;
      ok = get(in, x);
      v = x;
    }
  };
  auto quat = [&](unsigned bit, std::optional<Eigen::Quaterniond>& q) {
    if (ok && (present & (1U << bit)) != 0) {
      Eigen::Quaterniond x;
      ok = get(in, x);
      q = x;
    }
  };
  if ((present & 1U) != 0) {
    std::int64_t t = 0;
    ok = in.i64(t);
    s.device_ns = t;
  }
  if (ok && (present & 2U) != 0) {
    std::uint32_t c = 0;
    ok = in.u32(c);
    s.counter = c;
  }
  vec(2, s.gyro);
  vec(3, s.accel);
  vec(4, s.free_accel);
  vec(5, s.mag);
  quat(6, s.orientation);
  quat(7, s.delta_q);
  vec(8, s.delta_v);
  if (!ok || in.remaining() != 0) {
    error = "imu_sample.v1: length does not match its presence bits";
    return std::nullopt;
  }
  return s;
}

// ------------------------------------------------------------ glove_sample.v1

std::vector<std::uint8_t> encode_glove_sample_v1(const GloveSample& s) {
  std::vector<std::uint8_t> b;
  b.reserve(32 + 16 * kGloveSensorCount);
  Out o(b);
  o.u8(kVersion);
  o.u8(static_cast<std::uint8_t>(s.hand));
  o.u8(static_cast<std::uint8_t>((s.device_ns ? 1 : 0) | (s.counter ? 2 : 0)));
  o.u8(0);
  o.u32(static_cast<std::uint32_t>(s.present.to_ulong()));
  o.i64(s.host_ns);
  if (s.device_ns) o.i64(*s.device_ns);
  if (s.counter) o.u32(*s.counter);
  for (std::size_t i = 0; i < kGloveSensorCount; ++i) {
    if (!s.present.test(i)) continue;
    o.f64(s.raw[i]);
    o.f64(s.normalized[i]);
  }
  return b;
}

std::optional<GloveSample> decode_glove_sample_v1(View data, std::string device_id,
                                                  std::string& error) {
  In in(data);
  GloveSample s;
  s.device_id = std::move(device_id);
  std::uint8_t version = 0, hand = 0, present = 0, pad = 0;
  std::uint32_t mask = 0;
  if (!(in.u8(version) && in.u8(hand) && in.u8(present) && in.u8(pad) && in.u32(mask) &&
        in.i64(s.host_ns))) {
    error = "glove_sample.v1: shorter than its 16-byte header";
    return std::nullopt;
  }
  if (version != kVersion || hand > 1 || present > 3 || mask >= (1U << kGloveSensorCount)) {
    error = "glove_sample.v1: bad version, hand, presence bits or sensor mask";
    return std::nullopt;
  }
  s.hand = static_cast<Hand>(hand);
  bool ok = true;
  if ((present & 1) != 0) {
    std::int64_t t = 0;
    ok = in.i64(t);
    s.device_ns = t;
  }
  if (ok && (present & 2) != 0) {
    std::uint32_t c = 0;
    ok = in.u32(c);
    s.counter = c;
  }
  for (std::size_t i = 0; ok && i < kGloveSensorCount; ++i) {
    if ((mask & (1U << i)) == 0) continue;
    s.present.set(i);
    ok = in.f64(s.raw[i]) && in.f64(s.normalized[i]);
  }
  if (!ok || in.remaining() != 0) {
    error = "glove_sample.v1: length does not match its sensor mask";
    return std::nullopt;
  }
  return s;
}

// ------------------------------------------------------------ frame.v1

std::vector<std::uint8_t> encode_frame_v1(const FrameRecord& f) {
  std::vector<std::uint8_t> b;
  b.reserve(16 + f.joints.size() * 120);
  Out o(b);
  o.u8(kVersion);
  o.u8(0);
  o.u8(0);
  o.u8(0);
  o.u32(static_cast<std::uint32_t>(f.joints.size()));
  o.i64(f.t_ns);
  for (const auto& j : f.joints) {
    o.str(j.name);
    o.u32(j.flags);
    for (const double v : j.pose) o.f64(v);
    for (const double v : j.velocity) o.f64(v);
  }
  return b;
}

std::optional<FrameRecord> decode_frame_v1(View data, std::string& error) {
  In in(data);
  std::uint8_t version = 0, pad = 0;
  std::uint32_t n = 0;
  FrameRecord f;
  if (!(in.u8(version) && in.u8(pad) && in.u8(pad) && in.u8(pad) && in.u32(n) && in.i64(f.t_ns))) {
    error = "frame.v1: shorter than its 16-byte header";
    return std::nullopt;
  }
  if (version != kVersion) {
    error = "frame.v1: version " + std::to_string(version) + ", expected 1";
    return std::nullopt;
  }
  // Each joint needs at least 4 + 4 + 96 bytes: never reserve more than fits.
  if (n > in.remaining() / 104) {
    error = "frame.v1: " + std::to_string(n) + " joints cannot fit in " +
            std::to_string(in.remaining()) + " bytes";
    return std::nullopt;
  }
  f.joints.resize(n);
  for (auto& j : f.joints) {
    bool ok = in.str(j.name) && in.u32(j.flags);
    for (double& v : j.pose) ok = ok && in.f64(v);
    for (double& v : j.velocity) ok = ok && in.f64(v);
    if (!ok) {
      error = "frame.v1: joint data cut short";
      return std::nullopt;
    }
  }
  if (in.remaining() != 0) {
    error = "frame.v1: " + std::to_string(in.remaining()) + " bytes after the last joint";
    return std::nullopt;
  }
  return f;
}

// ------------------------------------------------------------ events (v1: JSON)

std::optional<EventRecord> decode_event_json(View data, std::string& error) {
  const auto json = nlohmann::json::parse(data.begin(), data.end(), nullptr, false);
  const auto string_of = [&](const char* key) -> const std::string* {
    if (!json.is_object()) return nullptr;
    const auto it = json.find(key);
    return it != json.end() && it->is_string() ? it->get_ptr<const std::string*>() : nullptr;
  };
  const auto* kind = string_of("kind");
  const auto* source = string_of("source");
  const auto* message = string_of("message");
  const auto t = json.is_object() ? json.find("t_ns") : json.end();
  if (kind == nullptr || source == nullptr || message == nullptr || t == json.end() ||
      !t->is_number_integer() || (*kind != "state" && *kind != "error")) {
    error = "demtrack.Event (JSON): not an object with t_ns, kind, source and message";
    return std::nullopt;
  }
  return EventRecord{t->get<std::int64_t>(), *kind == "error" ? EventKind::error : EventKind::state,
                     *source, *message};
}

// ------------------------------------------------------------ clock

ClockMapping ClockMapping::now() {
  // Read monotonic between two realtime reads and take the realtime
  // midpoint: the pair is then good to the reads' own few hundred ns.
  timespec r0{}, m{}, r1{};
  clock_gettime(CLOCK_REALTIME, &r0);
  clock_gettime(CLOCK_MONOTONIC, &m);
  clock_gettime(CLOCK_REALTIME, &r1);
  const auto ns = [](const timespec& t) {
    return static_cast<std::int64_t>(t.tv_sec) * 1'000'000'000 + t.tv_nsec;
  };
  return {ns(m), ns(r0) + (ns(r1) - ns(r0)) / 2};
}

std::optional<ClockMapping> read_clock(const Reader& reader, std::string& error) {
  for (const auto& m : reader.metadata()) {
    if (m.metadata.name != kClockMetadata) continue;
    const auto& kv = m.metadata.metadata;
    const auto number = [&](const char* key, std::int64_t& out) {
      const auto it = kv.find(key);
      if (it == kv.end()) return false;
      const char* end = it->second.data() + it->second.size();
      const auto [ptr, ec] = std::from_chars(it->second.data(), end, out);
      return ec == std::errc() && ptr == end;
    };
    ClockMapping c;
    if (!number("monotonic_ns", c.monotonic_ns) || !number("realtime_ns", c.realtime_ns)) {
      error = "metadata '" + std::string(kClockMetadata) +
              "': monotonic_ns and realtime_ns must be integers";
      return std::nullopt;
    }
    return c;
  }
  return ClockMapping{};  // format v1: log times are the message times
}

// ------------------------------------------------------------ recorder

std::string_view to_string(EventKind k) { return k == EventKind::state ? "state" : "error"; }

Recorder::Recorder(std::unique_ptr<Output> out, WriterOptions options, ClockMapping clock)
    : writer_(std::move(out), std::move(options)), clock_(clock) {
  add_metadata("demtrack.recording",
               {{"format", "demtrack-recording-v2"},
                {"time_base",
                 "log and publish times CLOCK_REALTIME ns (message time + offset of "
                 "demtrack.clock); message times CLOCK_MONOTONIC ns"}});
  add_metadata(
      kClockMetadata,
      {{"monotonic_ns", std::to_string(clock_.monotonic_ns)},
       {"realtime_ns", std::to_string(clock_.realtime_ns)},
       {"log_time", "CLOCK_REALTIME ns = CLOCK_MONOTONIC ns + realtime_ns - monotonic_ns"}});
}

std::unique_ptr<Recorder> Recorder::open_file(const std::string& path, WriterOptions options,
                                              ClockMapping clock) {
  std::string err;
  int e = 0;
  auto file = FileOutput::open(path, err, OpenMode::replace, &e);
  auto r = std::make_unique<Recorder>(std::move(file), std::move(options), clock);
  if (!err.empty()) r->writer_.set_open_error(err, e);
  return r;
}

bool Recorder::reject(std::string why) {
  ++rejected_;
  last_rejection_ = std::move(why);
  return false;
}

bool Recorder::write(std::uint16_t channel, std::uint32_t& seq, std::int64_t t_ns, View data,
                     std::int64_t now_ns) {
  if (!recording()) {
    ++dropped_;
    return false;
  }
  if (channel == 0) {
    ++dropped_;
    return false;
  }
  if (t_ns < 0) return reject("negative timestamp " + std::to_string(t_ns));
  const std::int64_t wall = t_ns + clock_.offset_ns();
  if (wall < 0)
    return reject("timestamp " + std::to_string(t_ns) + " before the wall clock's 1970");
  const auto t = static_cast<std::uint64_t>(wall);
  if (!writer_.write_message(channel, seq++, t, t, data, now_ns)) {
    ++dropped_;
    return false;
  }
  return true;
}

bool Recorder::add_device(const DeviceInfo& d) {
  if (!recording()) return false;
  auto& dc = devices_[d.device_id];
  if (dc.packets != 0) return true;
  if (packet_schema_ == 0)
    packet_schema_ = writer_.add_schema("demtrack.Packet", "demtrack.layout", kPacketLayout);
  StringMap meta{{"device_id", d.device_id},
                 {"transport", std::string(to_string(d.transport))},
                 {"codec", d.codec}};
  if (!d.profile.empty()) meta["profile"] = d.profile;
  dc.packets = writer_.add_channel(packet_schema_, "/devices/" + d.device_id + "/packets",
                                   "demtrack.packet.v1", meta, kReplayedChunkGroup);
  return dc.packets != 0;
}

Recorder::DeviceChannels* Recorder::device(const std::string& id) {
  auto it = devices_.find(id);
  return it == devices_.end() ? nullptr : &it->second;
}

bool Recorder::record_packet(const Packet& p, std::int64_t now_ns) {
  if (!recording()) return ++dropped_, false;
  DeviceChannels* d = device(p.device_id);
  if (d == nullptr || d->packets == 0) {
    if (!add_device({p.device_id, p.transport, "", ""})) return ++dropped_, false;
    d = device(p.device_id);
  }
  const auto bytes = encode_packet(p);
  return write(d->packets, d->packet_seq, p.t_ns, bytes, now_ns);
}

bool Recorder::record_imu(const ImuSample& s, std::int64_t now_ns) {
  if (!recording()) return ++dropped_, false;
  const bool finite_all = (!s.gyro || finite(*s.gyro)) && (!s.accel || finite(*s.accel)) &&
                          (!s.free_accel || finite(*s.free_accel)) && (!s.mag || finite(*s.mag)) &&
                          (!s.orientation || finite(*s.orientation)) &&
                          (!s.delta_q || finite(*s.delta_q)) && (!s.delta_v || finite(*s.delta_v));
  if (!finite_all) return reject("IMU sample of " + s.device_id + " has a non-finite value");
  auto& d = devices_[s.device_id];
  if (d.imu == 0) {
    d.imu = writer_.add_channel(protobuf_schema_id(imu_schema_, "demtrack.msg.ImuSample"),
                                "/devices/" + s.device_id + "/imu", kProtobufEncoding,
                                {{"device_id", s.device_id}}, kDerivedChunkGroup);
  }
  const auto bytes = encode_imu_sample(s);
  return write(d.imu, d.imu_seq, s.host_ns, bytes, now_ns);
}

bool Recorder::record_glove(const GloveSample& s, std::int64_t now_ns) {
  if (!recording()) return ++dropped_, false;
  for (std::size_t i = 0; i < kGloveSensorCount; ++i)
    if (s.present.test(i) && !(std::isfinite(s.raw[i]) && std::isfinite(s.normalized[i])))
      return reject("glove sample of " + s.device_id + " has a non-finite value");
  auto& d = devices_[s.device_id];
  if (d.glove == 0) {
    d.glove = writer_.add_channel(protobuf_schema_id(glove_schema_, "demtrack.msg.GloveSample"),
                                  "/devices/" + s.device_id + "/glove", kProtobufEncoding,
                                  {{"device_id", s.device_id}}, kDerivedChunkGroup);
  }
  const auto bytes = encode_glove_sample(s);
  return write(d.glove, d.glove_seq, s.host_ns, bytes, now_ns);
}

namespace {

bool frame_finite(const FrameRecord& f) {
  for (const auto& j : f.joints) {
    for (const double v : j.pose)
      if (!std::isfinite(v)) return false;
    for (const double v : j.velocity)
      if (!std::isfinite(v)) return false;
  }
  return true;
}

}  // namespace

bool Recorder::record_frame(const FrameRecord& f, std::int64_t now_ns) {
  if (!recording()) return ++dropped_, false;
  if (!frame_finite(f))
    return reject("frame at " + std::to_string(f.t_ns) + " ns has a non-finite value");
  if (frames_ == 0) {
    frames_ = writer_.add_channel(protobuf_schema_id(frame_schema_, "demtrack.msg.Frame"),
                                  "/frames", kProtobufEncoding, {}, kDerivedChunkGroup);
  }
  const auto bytes = encode_frame(f);
  return write(frames_, frames_seq_, f.t_ns, bytes, now_ns);
}

bool Recorder::record_ground_truth(const FrameRecord& f, std::int64_t now_ns) {
  if (!recording()) return ++dropped_, false;
  if (!frame_finite(f))
    return reject("ground truth at " + std::to_string(f.t_ns) + " ns has a non-finite value");
  if (truth_ == 0) {
    truth_ = writer_.add_channel(protobuf_schema_id(frame_schema_, "demtrack.msg.Frame"),
                                 "/ground_truth", kProtobufEncoding, {{"source", "simulation"}},
                                 kDerivedChunkGroup);
  }
  const auto bytes = encode_frame(f);
  return write(truth_, truth_seq_, f.t_ns, bytes, now_ns);
}

std::uint16_t Recorder::protobuf_schema_id(std::uint16_t& id, std::string_view full_name) {
  if (id == 0) id = writer_.add_schema(full_name, kProtobufEncoding, protobuf_schema(full_name));
  return id;
}

bool Recorder::record_transforms(std::int64_t t_ns, std::span<const Transform> transforms,
                                 std::int64_t now_ns) {
  if (!recording()) return ++dropped_, false;
  const auto bytes =
      t_ns < 0 ? std::nullopt : encode_frame_transforms(t_ns + clock_.offset_ns(), transforms);
  if (!bytes)
    return reject("transforms at " + std::to_string(t_ns) +
                  " ns: negative time or non-finite value");
  if (tf_ == 0) {
    tf_ = writer_.add_channel(protobuf_schema_id(tf_schema_, "foxglove.FrameTransforms"), "/tf",
                              kProtobufEncoding, {}, kDerivedChunkGroup);
  }
  return write(tf_, tf_seq_, t_ns, *bytes, now_ns);
}

bool Recorder::record_bones(std::int64_t t_ns, std::span<const Bone> bones, std::int64_t now_ns) {
  if (!recording()) return ++dropped_, false;
  const auto bytes = t_ns < 0 ? std::nullopt : encode_bones_scene(t_ns + clock_.offset_ns(), bones);
  if (!bytes)
    return reject("bones at " + std::to_string(t_ns) + " ns: negative time or non-finite value");
  if (bones_ == 0) {
    bones_ = writer_.add_channel(protobuf_schema_id(scene_schema_, "foxglove.SceneUpdate"),
                                 "/agent/bones", kProtobufEncoding, {}, kDerivedChunkGroup);
  }
  return write(bones_, bones_seq_, t_ns, *bytes, now_ns);
}

bool Recorder::record_root_pose(std::int64_t t_ns, const Transform& pose, std::int64_t now_ns) {
  if (!recording()) return ++dropped_, false;
  const auto bytes =
      t_ns < 0 ? std::nullopt : encode_pose_in_frame(t_ns + clock_.offset_ns(), pose);
  if (!bytes)
    return reject("root pose at " + std::to_string(t_ns) +
                  " ns: negative time or non-finite value");
  if (root_ == 0) {
    root_ = writer_.add_channel(protobuf_schema_id(pose_schema_, "foxglove.PoseInFrame"),
                                "/agent/root_pose", kProtobufEncoding, {}, kDerivedChunkGroup);
  }
  return write(root_, root_seq_, t_ns, *bytes, now_ns);
}

bool Recorder::record_event(std::int64_t t_ns, EventKind kind, std::string_view source,
                            std::string_view message, std::int64_t now_ns) {
  if (!recording()) return ++dropped_, false;
  if (events_ == 0) {
    events_ = writer_.add_channel(protobuf_schema_id(event_schema_, "demtrack.msg.Event"),
                                  "/events", kProtobufEncoding, {}, kReplayedChunkGroup);
  }
  const auto bytes = encode_event({t_ns, kind, std::string(source), std::string(message)});
  return write(events_, events_seq_, t_ns, bytes, now_ns);
}

bool Recorder::attach(std::string_view prefix, std::string_view name, std::string_view media_type,
                      std::string_view content, std::int64_t t_ns) {
  if (!recording()) return ++dropped_, false;
  if (t_ns < 0) return reject("attachment with negative time");
  Attachment a;
  a.log_time = static_cast<std::uint64_t>(t_ns);
  a.name = std::string(prefix) + std::string(name);
  a.media_type = media_type;
  a.data.assign(content.begin(), content.end());
  if (!writer_.write_attachment(a)) return ++dropped_, false;
  return true;
}

bool Recorder::attach_configuration(std::string_view name, std::string_view media_type,
                                    std::string_view content, std::int64_t t_ns) {
  return attach("config/", name, media_type, content, t_ns);
}
bool Recorder::attach_profile(std::string_view name, std::string_view media_type,
                              std::string_view content, std::int64_t t_ns) {
  return attach("profiles/", name, media_type, content, t_ns);
}
bool Recorder::attach_calibration(std::string_view name, std::string_view media_type,
                                  std::string_view content, std::int64_t t_ns) {
  return attach("calibration/", name, media_type, content, t_ns);
}

bool Recorder::add_metadata(std::string_view name, const StringMap& values) {
  if (!recording()) return ++dropped_, false;
  if (!writer_.write_metadata({std::string(name), values})) return ++dropped_, false;
  return true;
}

bool Recorder::poll(std::int64_t now_ns) { return recording() && writer_.poll(now_ns); }

bool Recorder::close() { return writer_.close(); }

}  // namespace demtrack::mcap
