#include "sim/recording/recording.hpp"

#include <cmath>
#include <nlohmann/json.hpp>

#include "sim/mcap/mcap_bytes.hpp"

namespace demtrack::mcap {

using bytes::In;
using bytes::Out;
using View = std::span<const std::uint8_t>;

namespace {

constexpr std::uint8_t kVersion = 1;

// The schema texts: the encodings of recording.hpp, for a human reading
// the file without our source.
constexpr std::string_view kPacketLayout =
    "demtrack.packet.v1 (little-endian): u8 version=1, u8 transport (0 hid, 1 usb, 2 can), u8 kind "
    "(drivers/packet.hpp PacketKind), u8 can_flags, u8 endpoint, u8[3] zero, i64 t_ns "
    "(CLOCK_MONOTONIC), "
    "u64 seq, u32 can_id, u32 n, u8[n] bytes. device_id, transport and codec: channel metadata.";
constexpr std::string_view kImuLayout =
    "demtrack.imu_sample.v1 (little-endian): u8 version=1, u8 sensor, u16 present (bit 0 "
    "device_ns, 1 counter, "
    "2 gyro rad/s, 3 accel m/s^2, 4 free_accel m/s^2, 5 mag, 6 orientation, 7 delta_q, 8 delta_v "
    "m/s), u8 "
    "mag_unit (0 uT, 1 normalized), u8 frame (0 enu, 1 ned, 2 nwu), u8 status bits (0 "
    "orientation_valid, 1 clip "
    "acc, 2 clip gyro, 3 clip mag), u8 zero, u32 status raw, i64 host_ns, then present fields in "
    "bit order: i64 "
    "device_ns, u32 counter, vectors 3 f64 xyz, quaternions 4 f64 xyzw (sensor to earth frame).";
constexpr std::string_view kGloveLayout =
    "demtrack.glove_sample.v1 (little-endian): u8 version=1, u8 hand (0 left, 1 right), u8 present "
    "(bit 0 "
    "device_ns, 1 counter), u8 zero, u32 sensor mask (bit i = GloveSensor i), i64 host_ns, [i64 "
    "device_ns], "
    "[u32 counter], per present sensor in index order: f64 raw, f64 normalized.";
constexpr std::string_view kFrameLayout =
    "demtrack.frame.v1 (little-endian): u8 version=1, u8[3] zero, u32 joint count, i64 t_ns, per "
    "joint: u32 "
    "name length, UTF-8 name, u32 flags, 6 f64 DEM pose (e1 rotation vector rad, e2 linear part "
    "m), 6 f64 DEM "
    "velocity (angular rad/s, linear m/s).";

constexpr std::string_view kEventSchema = R"({
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "demtrack.Event",
  "description": "A daemon event: a state change or an error",
  "type": "object",
  "properties": {
    "t_ns": {"type": "integer", "description": "CLOCK_MONOTONIC time, ns"},
    "kind": {"type": "string", "enum": ["state", "error"]},
    "source": {"type": "string", "description": "component or device id"},
    "message": {"type": "string"}
  },
  "required": ["t_ns", "kind", "source", "message"]
})";

constexpr std::string_view kFrameTransformsSchema = R"({
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "foxglove.FrameTransforms",
  "description": "A list of transforms between coordinate frames",
  "type": "object",
  "properties": {
    "transforms": {
      "type": "array",
      "items": {
        "title": "foxglove.FrameTransform",
        "description": "The pose of the child frame in the parent frame",
        "type": "object",
        "properties": {
          "timestamp": {
            "type": "object",
            "properties": {
              "sec": {"type": "integer", "minimum": 0},
              "nsec": {"type": "integer", "minimum": 0, "maximum": 999999999}
            },
            "required": ["sec", "nsec"]
          },
          "parent_frame_id": {"type": "string"},
          "child_frame_id": {"type": "string"},
          "translation": {
            "type": "object",
            "description": "Translation of the child frame's origin in the parent frame, m",
            "properties": {"x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}},
            "required": ["x", "y", "z"]
          },
          "rotation": {
            "type": "object",
            "description": "Unit quaternion rotating child-frame vectors into the parent frame",
            "properties": {
              "x": {"type": "number"}, "y": {"type": "number"}, "z": {"type": "number"}, "w": {"type": "number"}
            },
            "required": ["x", "y", "z", "w"]
          }
        },
        "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation", "rotation"]
      }
    }
  },
  "required": ["transforms"]
})";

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

// Compact, keys in insertion order (the order the schemas list them);
// invalid UTF-8 in a device's text becomes U+FFFD instead of failing.
std::string dump(const nlohmann::ordered_json& j) {
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

View as_bytes(std::string_view s) {
  return {reinterpret_cast<const std::uint8_t*>(s.data()), s.size()};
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
  In in(data);
  std::uint8_t version = 0, transport = 0, kind = 0, pad = 0;
  std::uint32_t n = 0;
  if (!(in.u8(version) && in.u8(transport) && in.u8(kind) && in.u8(p.can_flags) &&
        in.u8(p.endpoint) && in.u8(pad) && in.u8(pad) && in.u8(pad) && in.i64(p.t_ns) &&
        in.u64(p.seq) && in.u32(p.can_id) && in.u32(n))) {
    error = "packet.v1: " + std::to_string(data.size()) + " bytes, shorter than its 32-byte header";
    return false;
  }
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
  if (in.remaining() != n || !in.view(n, payload)) {
    error = "packet.v1: declares " + std::to_string(n) + " payload bytes, holds " +
            std::to_string(in.remaining());
    return false;
  }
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

std::vector<std::uint8_t> encode_imu_sample(const ImuSample& s) {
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

std::optional<ImuSample> decode_imu_sample(View data, std::string device_id, std::string& error) {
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

std::vector<std::uint8_t> encode_glove_sample(const GloveSample& s) {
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

std::optional<GloveSample> decode_glove_sample(View data, std::string device_id,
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

std::vector<std::uint8_t> encode_frame(const FrameRecord& f) {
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

std::optional<FrameRecord> decode_frame(View data, std::string& error) {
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

// ------------------------------------------------------------ foxglove JSON

std::string_view frame_transforms_schema() { return kFrameTransformsSchema; }

std::optional<std::string> frame_transforms_json(std::int64_t t_ns,
                                                 std::span<const Transform> transforms) {
  if (t_ns < 0) return std::nullopt;
  const std::int64_t sec = t_ns / 1'000'000'000;
  const std::int64_t nsec = t_ns % 1'000'000'000;
  auto list = nlohmann::ordered_json::array();
  for (const auto& t : transforms) {
    if (!finite(t.translation_m) || !finite(t.rotation)) return std::nullopt;
    const auto& p = t.translation_m;
    const auto& q = t.rotation;
    list.push_back({{"timestamp", {{"sec", sec}, {"nsec", nsec}}},
                    {"parent_frame_id", t.parent},
                    {"child_frame_id", t.child},
                    {"translation", {{"x", p.x()}, {"y", p.y()}, {"z", p.z()}}},
                    {"rotation", {{"x", q.x()}, {"y", q.y()}, {"z", q.z()}, {"w", q.w()}}}});
  }
  return dump({{"transforms", std::move(list)}});
}

// ------------------------------------------------------------ recorder

std::string_view to_string(EventKind k) { return k == EventKind::state ? "state" : "error"; }

Recorder::Recorder(std::unique_ptr<Output> out, WriterOptions options)
    : writer_(std::move(out), std::move(options)) {
  add_metadata("demtrack.recording",
               {{"format", "demtrack-recording-v1"}, {"time_base", "CLOCK_MONOTONIC ns"}});
}

std::unique_ptr<Recorder> Recorder::open_file(const std::string& path, WriterOptions options) {
  std::string err;
  auto file = FileOutput::open(path, err);
  auto r = std::make_unique<Recorder>(std::move(file), std::move(options));
  if (!err.empty()) r->writer_.set_open_error(err);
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
  const auto t = static_cast<std::uint64_t>(t_ns);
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
                                   "demtrack.packet.v1", meta);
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
    if (imu_schema_ == 0)
      imu_schema_ = writer_.add_schema("demtrack.ImuSample", "demtrack.layout", kImuLayout);
    d.imu = writer_.add_channel(imu_schema_, "/devices/" + s.device_id + "/imu",
                                "demtrack.imu_sample.v1", {{"device_id", s.device_id}});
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
    if (glove_schema_ == 0)
      glove_schema_ = writer_.add_schema("demtrack.GloveSample", "demtrack.layout", kGloveLayout);
    d.glove = writer_.add_channel(glove_schema_, "/devices/" + s.device_id + "/glove",
                                  "demtrack.glove_sample.v1", {{"device_id", s.device_id}});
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
    if (frame_schema_ == 0)
      frame_schema_ = writer_.add_schema("demtrack.Frame", "demtrack.layout", kFrameLayout);
    frames_ = writer_.add_channel(frame_schema_, "/frames", "demtrack.frame.v1");
  }
  const auto bytes = encode_frame(f);
  return write(frames_, frames_seq_, f.t_ns, bytes, now_ns);
}

bool Recorder::record_ground_truth(const FrameRecord& f, std::int64_t now_ns) {
  if (!recording()) return ++dropped_, false;
  if (!frame_finite(f))
    return reject("ground truth at " + std::to_string(f.t_ns) + " ns has a non-finite value");
  if (truth_ == 0) {
    if (frame_schema_ == 0)
      frame_schema_ = writer_.add_schema("demtrack.Frame", "demtrack.layout", kFrameLayout);
    truth_ = writer_.add_channel(frame_schema_, "/ground_truth", "demtrack.frame.v1",
                                 {{"source", "simulation"}});
  }
  const auto bytes = encode_frame(f);
  return write(truth_, truth_seq_, f.t_ns, bytes, now_ns);
}

bool Recorder::record_transforms(std::int64_t t_ns, std::span<const Transform> transforms,
                                 std::int64_t now_ns) {
  if (!recording()) return ++dropped_, false;
  const auto json = frame_transforms_json(t_ns, transforms);
  if (!json)
    return reject("transforms at " + std::to_string(t_ns) +
                  " ns: negative time or non-finite value");
  if (tf_ == 0) {
    if (tf_schema_ == 0)
      tf_schema_ =
          writer_.add_schema("foxglove.FrameTransforms", "jsonschema", kFrameTransformsSchema);
    tf_ = writer_.add_channel(tf_schema_, "/tf", "json");
  }
  return write(tf_, tf_seq_, t_ns, as_bytes(*json), now_ns);
}

bool Recorder::record_event(std::int64_t t_ns, EventKind kind, std::string_view source,
                            std::string_view message, std::int64_t now_ns) {
  if (!recording()) return ++dropped_, false;
  if (events_ == 0) {
    if (event_schema_ == 0)
      event_schema_ = writer_.add_schema("demtrack.Event", "jsonschema", kEventSchema);
    events_ = writer_.add_channel(event_schema_, "/events", "json");
  }
  const std::string json =
      dump({{"t_ns", t_ns}, {"kind", to_string(kind)}, {"source", source}, {"message", message}});
  return write(events_, events_seq_, t_ns, as_bytes(json), now_ns);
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
