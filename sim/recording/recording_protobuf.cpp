// The protobuf encodings of recording.hpp: our structs to and from the
// generated messages of sim/recording/proto/, and the FileDescriptorSet
// schemas of the MCAP protobuf profile. The protobuf types stay in this
// file; everything else sees bytes.
#include <google/protobuf/descriptor.h>
#include <google/protobuf/descriptor.pb.h>

#include <cmath>
#include <map>
#include <numbers>
#include <set>

#include "demtrack/Event.pb.h"
#include "demtrack/Frame.pb.h"
#include "demtrack/GloveSample.pb.h"
#include "demtrack/ImuSample.pb.h"
#include "foxglove/FrameTransforms.pb.h"
#include "foxglove/PoseInFrame.pb.h"
#include "foxglove/SceneUpdate.pb.h"
#include "sim/recording/recording.hpp"

namespace demtrack::mcap {

using View = std::span<const std::uint8_t>;

namespace msg = demtrack::msg;

namespace {

constexpr double kDegPerRad = 180.0 / std::numbers::pi;

std::vector<std::uint8_t> serialize(const google::protobuf::MessageLite& m) {
  std::vector<std::uint8_t> b(m.ByteSizeLong());
  if (!b.empty()) m.SerializeWithCachedSizesToArray(b.data());
  return b;
}

bool parse(google::protobuf::MessageLite& m, View data) {
  return data.size() <= static_cast<std::size_t>(std::numeric_limits<int>::max()) &&
         m.ParseFromArray(data.data(), static_cast<int>(data.size()));
}

void put(foxglove::Vector3& out, const Eigen::Vector3d& v) {
  out.set_x(v.x());
  out.set_y(v.y());
  out.set_z(v.z());
}
void put(foxglove::Vector3& out, double x, double y, double z) {
  out.set_x(x);
  out.set_y(y);
  out.set_z(z);
}
void put(foxglove::Point3& out, const Eigen::Vector3d& v) {
  out.set_x(v.x());
  out.set_y(v.y());
  out.set_z(v.z());
}
void put(foxglove::Quaternion& out, const Eigen::Quaterniond& q) {
  out.set_x(q.x());
  out.set_y(q.y());
  out.set_z(q.z());
  out.set_w(q.w());
}
Eigen::Vector3d get(const foxglove::Vector3& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Quaterniond get(const foxglove::Quaternion& q) { return {q.w(), q.x(), q.y(), q.z()}; }

void stamp(google::protobuf::Timestamp& t, std::int64_t wall_ns) {
  t.set_seconds(wall_ns / 1'000'000'000);
  t.set_nanos(static_cast<std::int32_t>(wall_ns % 1'000'000'000));
}

bool finite(const Eigen::Vector3d& v) { return v.allFinite(); }
bool finite(const Eigen::Quaterniond& q) { return q.coeffs().allFinite(); }

// The 18 glove sensors, in GloveSensor order, as the message's fields.
using GloveField = msg::GloveSensorValue* (msg::GloveSample::*)();
using GloveConstField = const msg::GloveSensorValue& (msg::GloveSample::*)() const;
using GloveHas = bool (msg::GloveSample::*)() const;
struct GloveAccess {
  GloveField mutable_field;
  GloveConstField field;
  GloveHas has;
};
#define DEMTRACK_GLOVE_FIELD(n) \
  GloveAccess { &msg::GloveSample::mutable_##n, &msg::GloveSample::n, &msg::GloveSample::has_##n }
const std::array<GloveAccess, kGloveSensorCount> kGloveFields = {
    DEMTRACK_GLOVE_FIELD(thumb_near),  DEMTRACK_GLOVE_FIELD(thumb_far),
    DEMTRACK_GLOVE_FIELD(thumb_index), DEMTRACK_GLOVE_FIELD(index_near),
    DEMTRACK_GLOVE_FIELD(index_far),   DEMTRACK_GLOVE_FIELD(index_middle),
    DEMTRACK_GLOVE_FIELD(middle_near), DEMTRACK_GLOVE_FIELD(middle_far),
    DEMTRACK_GLOVE_FIELD(middle_ring), DEMTRACK_GLOVE_FIELD(ring_near),
    DEMTRACK_GLOVE_FIELD(ring_far),    DEMTRACK_GLOVE_FIELD(ring_little),
    DEMTRACK_GLOVE_FIELD(little_near), DEMTRACK_GLOVE_FIELD(little_far),
    DEMTRACK_GLOVE_FIELD(thumb_palm),  DEMTRACK_GLOVE_FIELD(wrist_bend),
    DEMTRACK_GLOVE_FIELD(wrist_pitch), DEMTRACK_GLOVE_FIELD(wrist_roll),
};
#undef DEMTRACK_GLOVE_FIELD

std::string unknown_encoding(std::string_view what, std::string_view encoding) {
  return std::string(what) + ": unknown message encoding '" + std::string(encoding) + "'";
}

}  // namespace

// ------------------------------------------------------------ ImuSample

std::vector<std::uint8_t> encode_imu_sample(const ImuSample& s) {
  msg::ImuSample m;
  m.set_monotonic_ns(s.host_ns);
  m.set_device_id(s.device_id);
  m.set_sensor(s.sensor);
  if (s.device_ns) m.set_device_ns(*s.device_ns);
  if (s.counter) m.set_counter(*s.counter);
  if (s.gyro) {
    put(*m.mutable_angular_velocity_rad_s(), *s.gyro);
    put(*m.mutable_angular_velocity_dps(), *s.gyro * kDegPerRad);
  }
  if (s.accel) put(*m.mutable_acceleration_m_s2(), *s.accel);
  if (s.free_accel) put(*m.mutable_free_acceleration_m_s2(), *s.free_accel);
  if (s.mag) put(*m.mutable_magnetic_field(), *s.mag);
  m.set_magnetic_field_unit(static_cast<msg::ImuSample::MagneticFieldUnit>(s.mag_unit));
  if (s.orientation) put(*m.mutable_orientation(), *s.orientation);
  if (s.delta_q) put(*m.mutable_delta_q(), *s.delta_q);
  if (s.delta_v) put(*m.mutable_delta_v_m_s(), *s.delta_v);
  m.set_earth_frame(static_cast<msg::ImuSample::EarthFrame>(s.frame));
  m.set_orientation_valid(s.status.orientation_valid);
  m.set_clipping_acc(s.status.clipping_acc);
  m.set_clipping_gyro(s.status.clipping_gyro);
  m.set_clipping_mag(s.status.clipping_mag);
  m.set_status_raw(s.status.raw);
  return serialize(m);
}

std::optional<ImuSample> decode_imu_sample(std::string_view encoding, View data,
                                           std::string device_id, std::string& error) {
  if (encoding == "demtrack.imu_sample.v1")
    return decode_imu_sample_v1(data, std::move(device_id), error);
  if (encoding != kProtobufEncoding) {
    error = unknown_encoding("imu sample", encoding);
    return std::nullopt;
  }
  msg::ImuSample m;
  if (!parse(m, data)) {
    error = "demtrack.ImuSample: not a valid protobuf message";
    return std::nullopt;
  }
  if (m.sensor() > 255 || m.magnetic_field_unit() > 1 || m.earth_frame() > 2) {
    error = "demtrack.ImuSample: sensor, magnetic field unit or earth frame out of range";
    return std::nullopt;
  }
  ImuSample s;
  s.device_id = std::move(device_id);
  s.sensor = static_cast<std::uint8_t>(m.sensor());
  s.host_ns = m.monotonic_ns();
  if (m.has_device_ns()) s.device_ns = m.device_ns();
  if (m.has_counter()) s.counter = m.counter();
  if (m.has_angular_velocity_rad_s()) s.gyro = get(m.angular_velocity_rad_s());
  if (m.has_acceleration_m_s2()) s.accel = get(m.acceleration_m_s2());
  if (m.has_free_acceleration_m_s2()) s.free_accel = get(m.free_acceleration_m_s2());
  if (m.has_magnetic_field()) s.mag = get(m.magnetic_field());
  s.mag_unit = static_cast<MagUnit>(m.magnetic_field_unit());
  if (m.has_orientation()) s.orientation = get(m.orientation());
  if (m.has_delta_q()) s.delta_q = get(m.delta_q());
  if (m.has_delta_v_m_s()) s.delta_v = get(m.delta_v_m_s());
  s.frame = static_cast<EarthFrame>(m.earth_frame());
  s.status.orientation_valid = m.orientation_valid();
  s.status.clipping_acc = m.clipping_acc();
  s.status.clipping_gyro = m.clipping_gyro();
  s.status.clipping_mag = m.clipping_mag();
  s.status.raw = m.status_raw();
  return s;
}

// ------------------------------------------------------------ GloveSample

std::vector<std::uint8_t> encode_glove_sample(const GloveSample& s) {
  msg::GloveSample m;
  m.set_monotonic_ns(s.host_ns);
  m.set_device_id(s.device_id);
  if (s.device_ns) m.set_device_ns(*s.device_ns);
  if (s.counter) m.set_counter(*s.counter);
  m.set_hand(s.hand == Hand::left ? msg::GloveSample::LEFT : msg::GloveSample::RIGHT);
  for (std::size_t i = 0; i < kGloveSensorCount; ++i) {
    if (!s.present.test(i)) continue;
    msg::GloveSensorValue* v = (m.*kGloveFields[i].mutable_field)();
    v->set_raw(s.raw[i]);
    v->set_normalized(s.normalized[i]);
  }
  return serialize(m);
}

std::optional<GloveSample> decode_glove_sample(std::string_view encoding, View data,
                                               std::string device_id, std::string& error) {
  if (encoding == "demtrack.glove_sample.v1")
    return decode_glove_sample_v1(data, std::move(device_id), error);
  if (encoding != kProtobufEncoding) {
    error = unknown_encoding("glove sample", encoding);
    return std::nullopt;
  }
  msg::GloveSample m;
  if (!parse(m, data)) {
    error = "demtrack.GloveSample: not a valid protobuf message";
    return std::nullopt;
  }
  if (m.hand() > 1) {
    error = "demtrack.GloveSample: hand out of range";
    return std::nullopt;
  }
  GloveSample s;
  s.device_id = std::move(device_id);
  s.host_ns = m.monotonic_ns();
  if (m.has_device_ns()) s.device_ns = m.device_ns();
  if (m.has_counter()) s.counter = m.counter();
  s.hand = m.hand() == msg::GloveSample::LEFT ? Hand::left : Hand::right;
  for (std::size_t i = 0; i < kGloveSensorCount; ++i) {
    if (!(m.*kGloveFields[i].has)()) continue;
    const msg::GloveSensorValue& v = (m.*kGloveFields[i].field)();
    s.present.set(i);
    s.raw[i] = v.raw();
    s.normalized[i] = v.normalized();
  }
  return s;
}

// ------------------------------------------------------------ Frame

std::vector<std::uint8_t> encode_frame(const FrameRecord& f) {
  msg::Frame m;
  m.set_monotonic_ns(f.t_ns);
  m.mutable_joints()->Reserve(static_cast<int>(f.joints.size()));
  for (const JointState& j : f.joints) {
    msg::Joint* o = m.add_joints();
    o->set_name(j.name);
    const Eigen::Vector3d e1(j.pose[0], j.pose[1], j.pose[2]);
    o->set_angle_deg(e1.norm() * kDegPerRad);
    put(*o->mutable_rotation_vector_rad(), j.pose[0], j.pose[1], j.pose[2]);
    put(*o->mutable_dem_linear_m(), j.pose[3], j.pose[4], j.pose[5]);
    put(*o->mutable_angular_velocity_rad_s(), j.velocity[0], j.velocity[1], j.velocity[2]);
    put(*o->mutable_linear_velocity_m_s(), j.velocity[3], j.velocity[4], j.velocity[5]);
    o->set_orientation_valid((j.flags & 1U) != 0);
    o->set_orientation_tracked((j.flags & 2U) != 0);
    o->set_angular_velocity_valid((j.flags & 4U) != 0);
    o->set_linear_velocity_valid((j.flags & 8U) != 0);
    o->set_limit_active((j.flags & 16U) != 0);
    const auto source = static_cast<int>((j.flags >> 8U) & 0xFFU);
    // A source this schema does not name stays in `flags` only.
    if (msg::Joint::PoseSource_IsValid(source))
      o->set_pose_source(static_cast<msg::Joint::PoseSource>(source));
    o->set_flags(j.flags);
  }
  return serialize(m);
}

std::optional<FrameRecord> decode_frame(std::string_view encoding, View data, std::string& error) {
  if (encoding == "demtrack.frame.v1") return decode_frame_v1(data, error);
  if (encoding != kProtobufEncoding) {
    error = unknown_encoding("frame", encoding);
    return std::nullopt;
  }
  msg::Frame m;
  if (!parse(m, data)) {
    error = "demtrack.Frame: not a valid protobuf message";
    return std::nullopt;
  }
  FrameRecord f;
  f.t_ns = m.monotonic_ns();
  f.joints.reserve(static_cast<std::size_t>(m.joints_size()));
  for (const msg::Joint& j : m.joints()) {
    JointState s;
    s.name = j.name();
    const auto& r = j.rotation_vector_rad();
    const auto& l = j.dem_linear_m();
    const auto& w = j.angular_velocity_rad_s();
    const auto& v = j.linear_velocity_m_s();
    s.pose = {r.x(), r.y(), r.z(), l.x(), l.y(), l.z()};
    s.velocity = {w.x(), w.y(), w.z(), v.x(), v.y(), v.z()};
    s.flags = j.flags();
    f.joints.push_back(std::move(s));
  }
  return f;
}

// ------------------------------------------------------------ Event

std::vector<std::uint8_t> encode_event(const EventRecord& e) {
  msg::Event m;
  m.set_monotonic_ns(e.t_ns);
  m.set_kind(e.kind == EventKind::error ? msg::Event::ERROR : msg::Event::STATE);
  m.set_source(e.source);
  m.set_message(e.message);
  return serialize(m);
}

std::optional<EventRecord> decode_event(std::string_view encoding, View data, std::string& error) {
  if (encoding == "json") return decode_event_json(data, error);
  if (encoding != kProtobufEncoding) {
    error = unknown_encoding("event", encoding);
    return std::nullopt;
  }
  msg::Event m;
  if (!parse(m, data) || m.kind() > 1) {
    error = "demtrack.Event: not a valid protobuf message";
    return std::nullopt;
  }
  return EventRecord{m.monotonic_ns(),
                     m.kind() == msg::Event::ERROR ? EventKind::error : EventKind::state,
                     m.source(), m.message()};
}

// ------------------------------------------------------------ foxglove

std::optional<std::vector<std::uint8_t>> encode_frame_transforms(
    std::int64_t wall_ns, std::span<const Transform> transforms) {
  if (wall_ns < 0) return std::nullopt;
  foxglove::FrameTransforms m;
  m.mutable_transforms()->Reserve(static_cast<int>(transforms.size()));
  for (const Transform& t : transforms) {
    if (!finite(t.translation_m) || !finite(t.rotation)) return std::nullopt;
    foxglove::FrameTransform* o = m.add_transforms();
    stamp(*o->mutable_timestamp(), wall_ns);
    o->set_parent_frame_id(t.parent);
    o->set_child_frame_id(t.child);
    put(*o->mutable_translation(), t.translation_m);
    put(*o->mutable_rotation(), t.rotation);
  }
  return serialize(m);
}

std::optional<std::vector<std::uint8_t>> encode_bones_scene(std::int64_t wall_ns,
                                                            std::span<const Bone> bones) {
  if (wall_ns < 0) return std::nullopt;
  foxglove::SceneUpdate m;
  foxglove::SceneEntity* e = m.add_entities();
  stamp(*e->mutable_timestamp(), wall_ns);
  e->set_frame_id("world");
  e->set_id("agent");
  // One point per joint and a pair of indices per bone: each joint's
  // position is written once (what keeps the channel small).
  foxglove::LinePrimitive* lines = e->add_lines();
  lines->set_type(foxglove::LinePrimitive::LINE_LIST);
  lines->mutable_pose()->mutable_orientation()->set_w(1);
  lines->set_thickness(4);  // screen pixels: visible at any zoom
  lines->set_scale_invariant(true);
  auto* color = lines->mutable_color();
  color->set_r(0.2);
  color->set_g(0.6);
  color->set_b(1.0);
  color->set_a(1.0);
  std::map<std::string_view, std::uint32_t> index;
  const auto point = [&](std::string_view joint, const Eigen::Vector3d& p) {
    const auto [it, added] = index.emplace(joint, static_cast<std::uint32_t>(index.size()));
    if (added) put(*lines->add_points(), p);
    return it->second;
  };
  for (const Bone& b : bones) {
    if (!finite(b.from_m) || !finite(b.to_m)) return std::nullopt;
    lines->add_indices(point(b.parent, b.from_m));
    lines->add_indices(point(b.joint, b.to_m));
  }
  return serialize(m);
}

std::optional<std::vector<std::uint8_t>> encode_pose_in_frame(std::int64_t wall_ns,
                                                              const Transform& pose) {
  if (wall_ns < 0 || !finite(pose.translation_m) || !finite(pose.rotation)) return std::nullopt;
  foxglove::PoseInFrame m;
  stamp(*m.mutable_timestamp(), wall_ns);
  m.set_frame_id(pose.parent);
  put(*m.mutable_pose()->mutable_position(), pose.translation_m);
  put(*m.mutable_pose()->mutable_orientation(), pose.rotation);
  return serialize(m);
}

// ------------------------------------------------------------ schemas

std::vector<std::uint8_t> protobuf_schema(std::string_view full_name) {
  const google::protobuf::Descriptor* d =
      google::protobuf::DescriptorPool::generated_pool()->FindMessageTypeByName(
          std::string(full_name));
  if (d == nullptr) return {};
  // Dependencies before dependents, each file once, as the profile asks.
  google::protobuf::FileDescriptorSet set;
  std::set<std::string> added;
  const auto add = [&](const auto& self, const google::protobuf::FileDescriptor* f) -> void {
    if (!added.insert(f->name()).second) return;
    for (int i = 0; i < f->dependency_count(); ++i) self(self, f->dependency(i));
    f->CopyTo(set.add_file());
  };
  add(add, d->file());
  std::vector<std::uint8_t> b(set.ByteSizeLong());
  if (!b.empty()) set.SerializeToArray(b.data(), static_cast<int>(b.size()));
  return b;
}

}  // namespace demtrack::mcap
