#include "sim/trainee/simulated_trainee.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <filesystem>
#include <numeric>
#include <stdexcept>

#include "devices/dbc/dbc_parser.hpp"
#include "devices/glove_5dt/glove_5dt.hpp"
#include "devices/pipeline/pipeline.hpp"
#include "devices/profiles/builtin_profiles.hpp"
#include "devices/profiles/device_profile.hpp"
#include "sim/devices/sim_device_5dt.hpp"
#include "sim/devices/sim_device_hid_sensor.hpp"
#include "sim/devices/sim_device_imu.hpp"
#include "sim/devices/sim_device_link.hpp"
#include "sim/devices/sim_device_xbus.hpp"
#include "sim/devices/sim_device_xsens_can.hpp"
#include "sim/motion/calibration_motion.hpp"
#include "sim/motion/clip_motion.hpp"
#include "sim/motion/motion_library.hpp"

namespace demtrack::sim {

std::string_view to_string(SimDeviceKind k) {
  switch (k) {
    case SimDeviceKind::glove_5dt_14: return "glove_5dt_14";
    case SimDeviceKind::glove_5dt_5: return "glove_5dt_5";
    case SimDeviceKind::xsens_usb: return "xsens_usb";
    case SimDeviceKind::xsens_can: return "xsens_can";
    case SimDeviceKind::hid_sensor: return "hid_sensor";
  }
  return "unknown";
}

std::optional<SimDeviceKind> sim_device_kind_from_string(std::string_view name) {
  for (const auto k :
       {SimDeviceKind::glove_5dt_14, SimDeviceKind::glove_5dt_5, SimDeviceKind::xsens_usb,
        SimDeviceKind::xsens_can, SimDeviceKind::hid_sensor}) {
    if (to_string(k) == name) return k;
  }
  return std::nullopt;
}

TraineeConfig TraineeConfig::standard_station(std::uint64_t seed, bool with_torso) {
  TraineeConfig c;
  c.seed = seed;
  for (const Hand hand : {Hand::left, Hand::right}) {
    SimDeviceSpec g;
    g.slot = hand == Hand::left ? "left_glove" : "right_glove";
    g.kind = SimDeviceKind::glove_5dt_14;
    g.hand = hand;
    c.devices.push_back(g);
  }
  for (const char* side : {"left", "right"}) {
    for (const char* segment : {"upper_arm", "forearm", "hand"}) {
      SimDeviceSpec d;
      d.slot = std::string(side) + "_" + segment;
      d.kind = SimDeviceKind::xsens_usb;
      d.segment = d.slot;
      c.devices.push_back(d);
    }
  }
  if (with_torso) {
    SimDeviceSpec d;
    d.slot = "chest";
    d.kind = SimDeviceKind::xsens_usb;
    d.segment = "chest";
    c.devices.push_back(d);
  }
  return c;
}

namespace {

constexpr double kSessionBlendS = 0.5;  // cross-fade between consecutive sessions
/// Cross-fade from the calibration prelude into the first session: within
/// the prelude's return to neutral after the last averaging window.
constexpr double kPreludeBlendS = 0.2;
constexpr double kMotionLookaheadS = 5;  // motion built this far ahead of the present
/// Motion kept behind the newest advance() (truth() is exact this far back).
constexpr double kMotionRetainS = 30;
/// Samples are generated this far past the advance time, so a sample whose
/// jitter moves it earlier than its nominal time is never missed.
constexpr double kSampleLookaheadS = 5e-3;

bool is_glove(SimDeviceKind k) {
  return k == SimDeviceKind::glove_5dt_14 || k == SimDeviceKind::glove_5dt_5;
}

[[noreturn]] void fail(const SimDeviceSpec& d, std::size_t index, const std::string& why) {
  throw std::invalid_argument("simulated device " + std::to_string(index) + " ('" + d.slot + "', " +
                              std::string(to_string(d.kind)) + "): " + why);
}

// Serial strings keep to the drivers' id character set (device_info.hpp).
std::string serial_for(const std::string& slot) {
  std::string s = "SIM-";
  for (const char c : slot) {
    const bool ok = (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    s.push_back(ok ? c : '_');
  }
  return s;
}

std::string hex4(std::uint16_t v) {
  char b[8];
  std::snprintf(b, sizeof b, "%04x", v);
  return b;
}

std::string default_profile(const SimDeviceSpec& d) {
  const char* hand = d.hand == Hand::left ? "left" : "right";
  switch (d.kind) {
    case SimDeviceKind::glove_5dt_14: return std::string("5dt-ultra-14-") + hand;
    case SimDeviceKind::glove_5dt_5: return std::string("5dt-ultra-5-") + hand;
    case SimDeviceKind::xsens_usb: return "xsens-mti-usb";
    case SimDeviceKind::xsens_can: return "xsens-mti680-can";
    case SimDeviceKind::hid_sensor: return "hid-sensor-imu";
  }
  return {};
}

double default_rate(SimDeviceKind k) { return is_glove(k) ? 75.0 : 100.0; }

std::string_view codec_of(SimDeviceKind k) {
  switch (k) {
    case SimDeviceKind::glove_5dt_14:
    case SimDeviceKind::glove_5dt_5: return "5dt-ultra";
    case SimDeviceKind::xsens_usb: return "xbus";
    case SimDeviceKind::xsens_can: return "mti-can";
    case SimDeviceKind::hid_sensor: return "hid-sensor";
  }
  return {};
}

DeviceProfile find_profile(const SimDeviceSpec& d, std::size_t index,
                           const std::vector<std::string>& dirs) {
  std::vector<std::string> search = dirs;
  search.push_back(builtin_profile_dir());
  for (const std::string& dir : search) {
    const std::string path = dir + "/" + d.profile + ".toml";
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) continue;
    ProfileLoadResult r = load_profile(path);
    if (!r.profile) {
      fail(d, index,
           "profile " + path + " does not load: " +
               (r.errors.empty() ? std::string("?") : r.errors.front().to_string()));
    }
    if (r.profile->name != d.profile) {
      fail(d, index, "profile file " + path + " names itself '" + r.profile->name + "'");
    }
    return std::move(*r.profile);
  }
  std::string where;
  for (const auto& s : search) where += (where.empty() ? "" : ", ") + s;
  fail(d, index, "no profile '" + d.profile + "' in " + where);
}

struct SimDevice {
  SimDeviceSpec spec;
  DeviceProfile profile;
  SimLink link;
  double period_s = 0.01;
  // IMUs
  std::unique_ptr<ImuModel> imu;
  std::unique_ptr<DeviceOrientation> orientation;
  std::unique_ptr<SimXbusDevice> xbus;
  std::unique_ptr<SimXsensCanDevice> can;
  std::unique_ptr<SimHidSensorDevice> hid;
  // Gloves
  std::unique_ptr<Sim5dtGlove> glove;
  std::uint64_t next_report = 0;  // index of the next glove report (t = index · period)
  // Packets made, not yet due; and fault state.
  std::deque<Packet> pending;
  std::vector<Packet> scratch;
  PowerUp power_up;
  bool restart_pending = false;
  bool plugged = true;
  bool stalled = false;
  double garbage = 0;
  Rng fault_rng;
  std::uint64_t encode_failures = 0;

  SimDevice(SimDeviceSpec s, DeviceProfile p, SimLink l, std::uint64_t fault_seed)
      : spec(std::move(s)), profile(std::move(p)), link(std::move(l)), fault_rng(fault_seed) {}
};

}  // namespace

struct SimulatedTrainee::Impl {
  TraineeConfig config;
  std::vector<SimDeviceSpec> specs;
  skel::Skeleton skeleton;
  mutable std::unique_ptr<Session> motion = std::make_unique<Session>();
  mutable std::uint64_t sessions = 0;  // sessions added so far
  std::vector<SimDevice> devices;
  std::vector<std::uint8_t> no_descriptor;

  explicit Impl(TraineeConfig c)
      : config(std::move(c)), skeleton(skel::Skeleton::from_measurements(checked(config.body))) {}

  static const skel::BodyMeasurements& checked(const skel::BodyMeasurements& m) {
    if (auto e = skel::validate(m)) throw std::invalid_argument("simulated trainee body: " + *e);
    return m;
  }

  // Extends the motion with further sessions until it covers motion time t.
  void ensure_motion(double t) const {
    bool prelude = false;
    if (sessions == 0 && motion->timeline().empty() && config.calibration) {
      motion->add(calibration_prelude(*config.calibration), 0);
      prelude = true;
    }
    while (sessions == 0 || motion->duration() < t) {
      const double before = motion->duration();
      if (config.clip) {
        add_clip(prelude);
        // A piece that does not lengthen the motion would be added forever.
        if (!(motion->duration() > before)) {
          throw std::invalid_argument(
              "simulated trainee: the clip is too short to perform (no length and no "
              "cross-fade)");
        }
      } else {
        const double blend = sessions > 0 ? kSessionBlendS : (prelude ? kPreludeBlendS : 0.0);
        motion->add(make_session(config.seed + sessions, config.session_s), blend);
      }
      ++sessions;
    }
  }

  // One performance of the clip (see TraineeConfig::clip): each starts
  // and ends still and holds its last pose for the cross-fade's length, so
  // the next one fades in over that hold, starting where the last ended on
  // the floor; no performance is cut short however short the clip.
  mutable Eigen::Vector3d clip_offset = Eigen::Vector3d::Zero();
  void add_clip(bool after_prelude) const {
    const bool first = sessions == 0;
    const double blend = std::max(0.0, config.clip_blend_s);
    if (first && after_prelude && blend > 0) {
      // The trainee stands relaxed for the cross-fade's length before
      // easing into the clip: a fade reaching back into the prelude would
      // move the hands out of the last calibration pose while the daemon
      // is still averaging it (the spread pose's window ends 0.24 s before
      // the prelude does).
      motion->add(
          std::make_unique<KeyframeMotion>(
              "after_calibration",
              std::vector<KeyframeMotion::Key>{{0.0, neutral_pose()}, {blend, neutral_pose()}}),
          0.0);
    }
    // Each performance lasts at least two cross-fades, so even a clip of a
    // single frame moves the session on by one.
    const double playback = ClipPlayback(config.clip, blend, clip_offset).playback_end();
    const double hold = blend + std::max(0.0, blend - playback);
    auto play = std::make_unique<ClipPlayback>(config.clip, blend, clip_offset, hold);
    const double length = play->duration();
    const bool scripted_hands = !config.clip_drives_fingers[0] || !config.clip_drives_fingers[1];
    std::unique_ptr<Motion> piece = std::move(play);
    if (scripted_hands) {
      piece = std::make_unique<WithHands>(
          std::move(piece), make_session(config.seed + sessions, std::max(1.0, length)),
          std::array<bool, 2>{!config.clip_drives_fingers[0], !config.clip_drives_fingers[1]});
    }
    motion->add(std::move(piece), first && !after_prelude ? 0.0 : blend);
    Eigen::Vector3d moved = config.clip->angles(config.clip->duration()).root_position -
                            config.clip->angles(0).root_position;
    moved.z() = 0;
    clip_offset += moved;
  }

  void build_devices();
  void generate(SimDevice& d, double t);
  void emit_imu(SimDevice& d, const ImuReading& r);
};

void SimulatedTrainee::Impl::build_devices() {
  if (!(config.session_s >= 1.0) || !std::isfinite(config.session_s)) {
    throw std::invalid_argument("simulated trainee: session_s must be ≥ 1 s");
  }
  Rng master(config.seed ^ 0x5EEDDE51CE5ULL);
  const double earth_field = config.imu_errors.earth_field.norm();
  std::size_t can_index = 0;
  for (std::size_t i = 0; i < config.devices.size(); ++i) {
    SimDeviceSpec d = config.devices[i];
    Rng rng = master.fork();  // one independent stream per device, in device order
    if (d.slot.empty()) fail(d, i, "empty slot name");
    for (std::size_t j = 0; j < i; ++j) {
      if (specs[j].slot == d.slot) fail(d, i, "slot name used twice");
    }
    if (d.profile.empty()) d.profile = default_profile(d);
    DeviceProfile profile = find_profile(d, i, config.profile_dirs);
    if (profile.codec != codec_of(d.kind)) {
      fail(d, i,
           "profile '" + profile.name + "' uses codec '" + profile.codec + "', this kind needs '" +
               std::string(codec_of(d.kind)) + "'");
    }
    const double rate = d.rate_hz.value_or(default_rate(d.kind));
    if (!(rate > 0 && rate <= 2000)) fail(d, i, "rate_hz must be in (0, 2000]");
    d.rate_hz = rate;
    if (!(d.mount_error >= 0 && d.mount_error <= 3.14159265358979323846)) {
      fail(d, i, "mount_error must be in [0, π] rad");
    }

    // Identity on the bus (drivers/device_info.hpp format) and the model.
    Transport transport = Transport::hid;
    PacketKind kind = PacketKind::hid_input;
    std::optional<Glove5dtModel> glove_model;
    if (is_glove(d.kind)) {
      const Glove5dtModel want{
          d.hand, static_cast<std::uint8_t>(d.kind == SimDeviceKind::glove_5dt_14 ? 14 : 5),
          Glove5dtLink::wired};
      const auto& g = *profile.glove_5dt;
      if (g.sensors != want.sensors || g.hand != want.hand) {
        fail(d, i,
             "profile '" + profile.name + "' is a " + std::to_string(g.sensors) + "-sensor " +
                 (g.hand == Hand::left ? "left" : "right") + " glove, the spec asks for a " +
                 std::to_string(want.sensors) + "-sensor " +
                 (want.hand == Hand::left ? "left" : "right") + " one");
      }
      // The profile's wired PID names the model (PROTOCOLS.md §1).
      std::uint16_t pid = glove_5dt_pid(want);
      for (const std::uint16_t p : profile.match.pids) {
        if (glove_5dt_model(p) == want) {
          pid = p;
          break;
        }
      }
      glove_model = glove_5dt_model(pid);
      if (d.device_id.empty()) {
        d.device_id =
            "hid:" + hex4(k5dtVendorId) + ":" + hex4(pid) + ":sn=" + serial_for(d.slot) + ":if0";
      }
    } else if (d.kind == SimDeviceKind::xsens_usb) {
      transport = Transport::usb;
      kind = PacketKind::usb_in;
      // An MTi-30 (AHRS: it has an orientation output) when the profile
      // lists one, else the profile's first product.
      const auto& pids = profile.match.pids;
      std::uint16_t pid = 0x0003;
      if (!pids.empty() && std::find(pids.begin(), pids.end(), pid) == pids.end()) pid = pids[0];
      if (d.device_id.empty()) {
        d.device_id = "usb:" + hex4(profile.match.vid.value_or(0x2639)) + ":" + hex4(pid) +
                      ":sn=" + serial_for(d.slot);
      }
    } else if (d.kind == SimDeviceKind::xsens_can) {
      transport = Transport::can;
      kind = PacketKind::can;
      if (d.device_id.empty()) d.device_id = "can:if=vcan-sim" + std::to_string(can_index);
      ++can_index;
    } else {
      const std::uint16_t vid = profile.match.vid.value_or(0x1209);  // pid.codes
      const std::uint16_t pid = profile.match.pids.empty() ? 0x0001 : profile.match.pids[0];
      if (d.device_id.empty()) {
        d.device_id = "hid:" + hex4(vid) + ":" + hex4(pid) + ":sn=" + serial_for(d.slot) + ":if0";
      }
    }
    for (std::size_t j = 0; j < i; ++j) {
      if (specs[j].device_id == d.device_id) fail(d, i, "device id " + d.device_id + " used twice");
    }

    const std::uint64_t link_seed = rng.next();
    const std::uint64_t model_seed = rng.next();
    const std::uint64_t device_seed = rng.next();
    const std::uint64_t fault_seed = rng.next();
    SimDevice dev(d, profile, SimLink(d.device_id, transport, kind, config.start_ns, {}, link_seed),
                  fault_seed);
    dev.period_s = 1.0 / rate;

    if (glove_model) {
      GloveErrors e = config.glove_errors;
      e.rate_hz = rate;
      dev.glove = std::make_unique<Sim5dtGlove>(*glove_model, e, model_seed);
    } else {
      if (profile.imus.empty()) fail(d, i, "profile '" + profile.name + "' has no [[imu]]");
      const ImuChannel& ch = profile.imus.front();
      if (d.segment.empty()) d.segment = ch.segment;
      dev.spec.segment = d.segment;
      const auto segment = segment_joint(d.segment);
      if (!segment) fail(d, i, "segment '" + d.segment + "' is not on the skeleton");
      // sensor → segment = nominal (the profile's axes: v_segment =
      // axes.matrix() · v_sensor) · error, the error turning the sensor's
      // own axes by up to mount_error about a random axis.
      Eigen::Vector3d axis(rng.normal(), rng.normal(), rng.normal());
      if (axis.norm() < 1e-9) axis = Eigen::Vector3d::UnitZ();
      const double angle = rng.uniform(0.0, d.mount_error);
      ImuMount mount;
      mount.segment = *segment;
      mount.sensor_to_segment = (Eigen::Quaterniond(ch.axes.matrix()) *
                                 Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized())))
                                    .normalized();
      const skel::JointInfo& info = skeleton.info(*segment);
      mount.offset = info.bone_axis * (0.5 * info.bone_length);  // halfway along the bone
      ImuErrors e = config.imu_errors;
      e.rate_hz = rate;
      dev.imu = std::make_unique<ImuModel>(mount, e, model_seed);
      dev.orientation = std::make_unique<DeviceOrientation>(device_seed);
      if (d.kind == SimDeviceKind::xsens_usb) {
        if (!profile.xbus) fail(d, i, "profile '" + profile.name + "' has no [xbus] output");
        dev.xbus = std::make_unique<SimXbusDevice>(profile.xbus->output, earth_field, device_seed);
      } else if (d.kind == SimDeviceKind::xsens_can) {
        if (!profile.mti_can) fail(d, i, "profile '" + profile.name + "' has no [mti_can]");
        auto db = dbc::parse_file(profile.mti_can->dbc);
        if (!db.database) fail(d, i, "DBC does not load: " + db.error->to_string());
        std::string error;
        auto layout = MtiCanLayout::bind(
            std::make_shared<const dbc::Database>(std::move(*db.database)), error);
        if (!layout) fail(d, i, "DBC does not fit the MTi: " + error);
        dev.can = std::make_unique<SimXsensCanDevice>(std::move(*layout), profile.mti_can->group,
                                                      d.can_base_id);
      } else {
        dev.hid = std::make_unique<SimHidSensorDevice>();
      }
    }
    specs.push_back(d);
    devices.push_back(std::move(dev));
  }
}

void SimulatedTrainee::Impl::emit_imu(SimDevice& d, const ImuReading& r) {
  if (d.restart_pending) {
    d.power_up = {r.counter, r.device_t};
    d.restart_pending = false;
  }
  const Eigen::Quaterniond q = d.orientation->report(r.true_orientation);
  ImuSample s = reading_to_sample(r, d.power_up, &q);
  s.device_id = d.link.device_id();
  d.scratch.clear();
  std::string error;
  if (d.xbus) {
    error = d.xbus->emit(std::move(s), r.t, d.link, d.scratch);
  } else if (d.can) {
    // The MTi-680's magnetometer output is in a.u., like Xbus.
    if (s.mag) s.mag = *s.mag / config.imu_errors.earth_field.norm();
    s.mag_unit = MagUnit::normalized;
    error = d.can->emit(std::move(s), r.t, d.link, d.scratch);
  } else {
    error = d.hid->emit(s, r.t, d.link, d.scratch);
  }
  if (!error.empty()) ++d.encode_failures;
  for (Packet& p : d.scratch) d.pending.push_back(std::move(p));
}

void SimulatedTrainee::Impl::generate(SimDevice& d, double t) {
  if (d.imu) {
    for (const ImuReading& r : d.imu->advance(*motion, skeleton, t)) emit_imu(d, r);
    return;
  }
  const auto hand = static_cast<std::size_t>(d.spec.hand);
  while (static_cast<double>(d.next_report) * d.period_s < t) {
    const double ts = static_cast<double>(d.next_report) * d.period_s;
    ++d.next_report;
    const BodyAngles a = motion->angles(ts);
    if (auto report = d.glove->report(a.hands[hand], a.arms[hand])) {
      d.pending.push_back(d.link.make(ts, 0.0, {report->begin(), report->end()}));
    }
  }
}

SimulatedTrainee::SimulatedTrainee(TraineeConfig config)
    : impl_(std::make_unique<Impl>(std::move(config))) {
  impl_->build_devices();
  impl_->ensure_motion(kMotionLookaheadS);
}

SimulatedTrainee::~SimulatedTrainee() = default;

const TraineeConfig& SimulatedTrainee::config() const { return impl_->config; }
const std::vector<SimDeviceSpec>& SimulatedTrainee::devices() const { return impl_->specs; }

const std::vector<std::uint8_t>& SimulatedTrainee::report_descriptor(std::size_t device) const {
  const SimDevice& d = impl_->devices.at(device);
  return d.hid ? d.hid->report_descriptor() : impl_->no_descriptor;
}

const DeviceProfile& SimulatedTrainee::profile(std::size_t device) const {
  return impl_->devices.at(device).profile;
}

std::optional<ImuMount> SimulatedTrainee::imu_mount(std::size_t device) const {
  const SimDevice& d = impl_->devices.at(device);
  if (!d.imu) return std::nullopt;
  return d.imu->mount();
}

void SimulatedTrainee::advance(std::int64_t t_ns, std::vector<Packet>& out) {
  Impl& m = *impl_;
  const double t = static_cast<double>(t_ns - m.config.start_ns) * 1e-9;
  m.ensure_motion(t + kMotionLookaheadS);
  struct Due {
    std::int64_t t_ns;
    std::size_t device;
    Packet packet;
  };
  std::vector<Due> due;
  for (std::size_t i = 0; i < m.devices.size(); ++i) {
    SimDevice& d = m.devices[i];
    m.generate(d, t + kSampleLookaheadS);
    while (!d.pending.empty() && d.pending.front().t_ns <= t_ns) {
      Packet p = std::move(d.pending.front());
      d.pending.pop_front();
      if (!d.plugged || d.stalled) continue;  // sent into the void
      if (d.garbage > 0 && d.fault_rng.uniform() < d.garbage) corrupt(p.bytes, d.fault_rng);
      d.link.deliver(p);
      due.push_back({p.t_ns, i, std::move(p)});
    }
  }
  // Each device's packets are already in order: a stable sort by time
  // then device keeps every device's own order on ties.
  std::stable_sort(due.begin(), due.end(), [](const Due& a, const Due& b) {
    return a.t_ns != b.t_ns ? a.t_ns < b.t_ns : a.device < b.device;
  });
  out.reserve(out.size() + due.size());
  for (Due& d : due) out.push_back(std::move(d.packet));
  m.motion->drop_before(t - kMotionRetainS);
}

TruthFrame SimulatedTrainee::truth(std::int64_t t_ns) const {
  const double t = static_cast<double>(t_ns - impl_->config.start_ns) * 1e-9;
  impl_->ensure_motion(t + 1.0);
  return truth_at(*impl_->motion, impl_->skeleton, t);
}

const skel::Skeleton& SimulatedTrainee::skeleton() const { return impl_->skeleton; }
const Motion& SimulatedTrainee::motion() const { return *impl_->motion; }

void SimulatedTrainee::set_plugged(std::size_t device, bool plugged) {
  SimDevice& d = impl_->devices.at(device);
  if (plugged && !d.plugged) {
    // Re-enumeration: a fresh link and a device that powers up again —
    // counters and clock from 0, nothing of the old connection in flight.
    d.link.restart();
    d.pending.clear();
    d.restart_pending = true;
  }
  d.plugged = plugged;
}

void SimulatedTrainee::set_stalled(std::size_t device, bool stalled) {
  impl_->devices.at(device).stalled = stalled;
}

void SimulatedTrainee::set_garbage(std::size_t device, double fraction) {
  impl_->devices.at(device).garbage = std::isfinite(fraction) ? std::clamp(fraction, 0.0, 1.0) : 0;
}

}  // namespace demtrack::sim
