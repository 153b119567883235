#include "sim/recording/recording_convert.hpp"

#include <map>
#include <nlohmann/json.hpp>
#include <vector>

#include "sim/recording/recording.hpp"

namespace demtrack::mcap {

namespace {

constexpr std::string_view kPacketEncoding = "demtrack.packet.v1";

// What a v1 channel becomes.
enum class Kind : std::uint8_t { packets, imu, glove, frames, truth, events, tf, unknown };

Kind kind_of(const Channel& c) {
  const std::string& e = c.message_encoding;
  if (e == kPacketEncoding) return Kind::packets;
  if (e == "demtrack.imu_sample.v1") return Kind::imu;
  if (e == "demtrack.glove_sample.v1") return Kind::glove;
  if (e == "demtrack.frame.v1") return c.topic == "/ground_truth" ? Kind::truth : Kind::frames;
  if (e == "json" && c.topic == "/events") return Kind::events;
  if (e == "json" && c.topic == "/tf") return Kind::tf;
  return Kind::unknown;
}

std::string metadata_of(const Channel& c, const char* key) {
  const auto it = c.metadata.find(key);
  return it == c.metadata.end() ? std::string() : it->second;
}

Transport transport_of(const std::string& name) {
  for (const Transport t : {Transport::hid, Transport::usb, Transport::can})
    if (to_string(t) == name) return t;
  return Transport::hid;
}

// A v1 /tf message (foxglove.FrameTransforms as JSON) back into transforms.
std::optional<std::vector<Transform>> transforms_of_json(std::span<const std::uint8_t> data) {
  const auto json = nlohmann::json::parse(data.begin(), data.end(), nullptr, false);
  if (!json.is_object() || !json.contains("transforms") || !json["transforms"].is_array())
    return std::nullopt;
  std::vector<Transform> out;
  try {
    for (const auto& t : json["transforms"]) {
      Transform x;
      x.parent = t.at("parent_frame_id").get<std::string>();
      x.child = t.at("child_frame_id").get<std::string>();
      const auto& p = t.at("translation");
      x.translation_m = {p.at("x").get<double>(), p.at("y").get<double>(), p.at("z").get<double>()};
      const auto& q = t.at("rotation");
      x.rotation = Eigen::Quaterniond(q.at("w").get<double>(), q.at("x").get<double>(),
                                      q.at("y").get<double>(), q.at("z").get<double>());
      out.push_back(std::move(x));
    }
  } catch (const nlohmann::json::exception&) {
    return std::nullopt;
  }
  return out;
}

// The bones the transforms describe: each child frame's world position
// from its parent's (transforms list parents first, as the recorder
// writes them; a frame whose parent is unknown hangs from the world).
std::vector<Bone> bones_of(const std::vector<Transform>& transforms) {
  struct Pose {
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    Eigen::Vector3d p = Eigen::Vector3d::Zero();
  };
  std::map<std::string, Pose> world;
  std::vector<Bone> bones;
  for (const Transform& t : transforms) {
    const auto parent = world.find(t.parent);
    const Pose base = parent == world.end() ? Pose{} : parent->second;
    const Pose child{base.q * t.rotation, base.p + base.q * t.translation_m};
    world[t.child] = child;
    if (parent != world.end()) bones.push_back({t.parent, t.child, base.p, child.p});
  }
  return bones;
}

}  // namespace

ConvertReport convert_recording(const Reader& in, std::unique_ptr<Output> out,
                                const ConvertOptions& o) {
  ConvertReport rep;
  for (const auto& m : in.metadata()) {
    if (m.metadata.name == kClockMetadata) {
      rep.error = "already in the current format (it has '" + std::string(kClockMetadata) +
                  "' metadata): nothing to convert";
      return rep;
    }
  }
  const Statistics& stats = in.summary() && in.summary()->statistics ? *in.summary()->statistics
                                                                     : in.scanned_statistics();
  ClockMapping clock;
  if (o.first_message_wall_ns) {
    clock = {static_cast<std::int64_t>(stats.message_start_time), *o.first_message_wall_ns};
  } else {
    clock = {static_cast<std::int64_t>(stats.message_end_time), o.input_mtime_ns};
    rep.estimated_clock = true;
  }
  rep.offset_ns = clock.offset_ns();

  WriterOptions wo;
  wo.profile = "demtrack";
  Recorder rec(std::move(out), wo, clock);
  rec.add_metadata(
      "demtrack.converted",
      {{"from", "demtrack-recording-v1"},
       {"clock", rep.estimated_clock ? "estimated from the file's modification time: the wall "
                                       "clock of the last message"
                                     : "given: the wall clock of the first message"}});
  for (const auto& m : in.metadata()) {
    if (m.metadata.name == "demtrack.recording") continue;  // the Recorder wrote the current one
    rec.add_metadata(m.metadata.name, m.metadata.metadata);
  }
  for (const auto& a : in.attachments()) {
    const Attachment& x = a.attachment;
    rec.attach_named(x.name, x.media_type,
                     std::string_view(reinterpret_cast<const char*>(x.data.data()), x.data.size()),
                     static_cast<std::int64_t>(x.log_time));
  }
  std::map<std::uint16_t, Kind> kinds;
  for (const auto& [id, c] : in.channels()) {
    const Kind k = kind_of(c);
    kinds[id] = k;
    if (k == Kind::unknown) {
      if (rep.skipped_channels++ == 0)
        rep.first_problem = "channel '" + c.topic + "' (" + c.message_encoding +
                            "): not a demtrack channel, left out";
    } else if (k == Kind::packets) {
      rec.add_device({metadata_of(c, "device_id"), transport_of(metadata_of(c, "transport")),
                      metadata_of(c, "codec"), metadata_of(c, "profile")});
    }
  }

  const auto bad = [&](const MessageRef& m, const std::string& why) {
    if (rep.undecodable++ == 0 && rep.first_problem.empty())
      rep.first_problem = "message " + std::to_string(m.sequence) + " on '" + m.channel->topic +
                          "' at log time " + std::to_string(m.log_time) + ": " + why;
  };
  std::uint64_t done = 0;
  in.for_each_message(Order::file, [&](const MessageRef& m) {
    const auto t = static_cast<std::int64_t>(m.log_time);
    const Kind k = m.channel ? kinds[m.channel_id] : Kind::unknown;
    std::string why;
    bool wrote = false;
    switch (k) {
      case Kind::packets:
        if (auto p = decode_packet(m.data, metadata_of(*m.channel, "device_id"), why))
          wrote = rec.record_packet(*p, t);
        break;
      case Kind::imu:
        if (auto s = decode_imu_sample_v1(m.data, metadata_of(*m.channel, "device_id"), why))
          wrote = rec.record_imu(*s, t);
        break;
      case Kind::glove:
        if (auto s = decode_glove_sample_v1(m.data, metadata_of(*m.channel, "device_id"), why))
          wrote = rec.record_glove(*s, t);
        break;
      case Kind::frames:
      case Kind::truth:
        if (auto f = decode_frame_v1(m.data, why))
          wrote = k == Kind::frames ? rec.record_frame(*f, t) : rec.record_ground_truth(*f, t);
        break;
      case Kind::events:
        if (auto e = decode_event_json(m.data, why))
          wrote = rec.record_event(e->t_ns, e->kind, e->source, e->message, t);
        break;
      case Kind::tf:
        if (auto tf = transforms_of_json(m.data)) {
          wrote = rec.record_transforms(t, *tf, t);
          const auto bones = bones_of(*tf);
          if (wrote && !bones.empty() && rec.record_bones(t, bones, t)) ++rep.bones;
          if (wrote && !tf->empty() && tf->front().parent == "world" &&
              rec.record_root_pose(t, tf->front(), t))
            ++rep.bones;
        } else {
          why = "not foxglove.FrameTransforms JSON";
        }
        break;
      case Kind::unknown: return true;
    }
    if (wrote) {
      ++rep.messages;
    } else if (!rec.recording()) {
      return false;
    } else {
      bad(m, why.empty() ? rec.last_rejection() : why);
    }
    if (o.progress && !o.progress(++done)) {
      rep.stopped = true;
      return false;
    }
    return true;
  });
  rep.messages += rep.bones;
  if (!rec.close() || !rec.error().message.empty()) {
    rep.error = rec.error().message;
    return rep;
  }
  rep.ok = true;
  return rep;
}

}  // namespace demtrack::mcap
