#include "daemon/cli/accuracy_command.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <iomanip>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <vector>

#include "fusion/accuracy.hpp"
#include "sim/mcap/mcap_reader.hpp"
#include "sim/recording/recorded_pipeline.hpp"
#include "sim/recording/recording.hpp"

namespace demtrack::daemon {

namespace {

constexpr double kDeg = 180.0 / 3.14159265358979323846;

// One decoded frame.v1 message, ready to score.
struct Decoded {
  std::int64_t t_ns = 0;
  bool finite = true;  // every number of the record (pose and velocity) is
  fusion::ScoringFrame frame;
};

enum class Decode : std::uint8_t { ok, undecodable, incomplete };

// Frame records → scoring frames. Keeps the last record's joint order:
// every message of one recording names its joints alike, so the name
// lookup runs once.
class FrameDecoder {
 public:
  FrameDecoder() : skeleton_(skel::Skeleton::from_measurements({})) {}

  Decode decode(std::string_view encoding, std::span<const std::uint8_t> data, Decoded& out,
                std::string& why) {
    auto record = mcap::decode_frame(encoding, data, why);
    if (!record) return Decode::undecodable;
    if (!map_names(*record)) return Decode::incomplete;
    std::array<Eigen::Vector3d, skel::kJointCount> offset;
    for (std::size_t i = 0; i < record->joints.size(); ++i) {
      const mcap::JointState& js = record->joints[i];
      const bool finite =
          std::all_of(js.pose.begin(), js.pose.end(), [](double v) { return std::isfinite(v); }) &&
          std::all_of(js.velocity.begin(), js.velocity.end(),
                      [](double v) { return std::isfinite(v); });
      out.finite = out.finite && finite;
      const skel::JointIndex j = index_[i];
      const dem::DualQuat sigma =
          dem::exp(dem::Dem{Eigen::Vector3d(js.pose[0], js.pose[1], js.pose[2]),
                            Eigen::Vector3d(js.pose[3], js.pose[4], js.pose[5])});
      out.frame.rotation[j] = sigma.real;
      offset[j] = dem::translation(sigma);
      out.frame.angular_velocity[j] =
          Eigen::Vector3d(js.velocity[0], js.velocity[1], js.velocity[2]);
    }
    out.frame.hand_position = fusion::hand_positions(skeleton_, out.frame.rotation, offset);
    out.t_ns = record->t_ns;
    return Decode::ok;
  }

 private:
  // True when the record holds every skeleton joint exactly once.
  bool map_names(const mcap::FrameRecord& r) {
    if (r.joints.size() != skel::kJointCount) return false;
    bool same = names_.size() == r.joints.size();
    for (std::size_t i = 0; same && i < r.joints.size(); ++i) same = names_[i] == r.joints[i].name;
    if (same) return true;
    names_.clear();
    index_.clear();
    std::array<bool, skel::kJointCount> seen{};
    for (const mcap::JointState& js : r.joints) {
      const auto j = skeleton_.find(js.name);
      if (!j || seen[*j]) return false;
      seen[*j] = true;
      index_.push_back(*j);
      names_.push_back(js.name);
    }
    return true;
  }

  skel::Skeleton skeleton_;
  std::vector<std::string> names_;
  std::vector<skel::JointIndex> index_;
};

// What the recording holds, read once.
struct Recording {
  std::vector<Decoded> frames, truth;
  std::uint64_t first_ns = 0, last_ns = 0;
  std::optional<std::int64_t> calibration_end_ns;
  std::string calibration_plan;
  std::uint64_t undecodable = 0, incomplete = 0;
  std::string first_problem;
};

// A /frames or /ground_truth message into `d`. One that does not decode
// is counted in `rec` (the first named with its reason) and gives false.
bool decode_counted(FrameDecoder& decoder, const mcap::MessageRef& m, Decoded& d, Recording& rec) {
  std::string why;
  const Decode result = decoder.decode(m.channel->message_encoding, m.data, d, why);
  if (result == Decode::ok) return true;
  ++(result == Decode::undecodable ? rec.undecodable : rec.incomplete);
  if (rec.first_problem.empty()) {
    rec.first_problem = m.channel->topic + " at log time " + std::to_string(m.log_time) + " ns: " +
                        (result == Decode::undecodable ? why : "joints do not match the skeleton");
  }
  return false;
}

Recording read(const mcap::Reader& r) {
  Recording rec;
  FrameDecoder decoder;
  bool any = false;
  // Log times are wall-clock; frames and events carry CLOCK_MONOTONIC.
  std::string clock_error;
  const std::int64_t offset =
      mcap::read_clock(r, clock_error).value_or(mcap::ClockMapping{}).offset_ns();
  r.for_each_message(mcap::Order::log_time, [&](const mcap::MessageRef& m) {
    const auto t = static_cast<std::uint64_t>(static_cast<std::int64_t>(m.log_time) - offset);
    if (!any) rec.first_ns = t;
    any = true;
    rec.last_ns = std::max(rec.last_ns, t);
    if (!m.channel) return true;
    const std::string& topic = m.channel->topic;
    std::string why;
    if (topic == "/events") {
      if (const auto plan = sim::calibration_event_plan(m.channel->message_encoding, m.data, why)) {
        const auto end = static_cast<std::int64_t>(t) +
                         static_cast<std::int64_t>(std::llround(plan->duration_s() * 1e9));
        // The last calibration wins: it replaced what came before.
        rec.calibration_end_ns = end;
        rec.calibration_plan = plan->name;
      }
      return true;
    }
    if (topic != "/frames" && topic != "/ground_truth") return true;
    Decoded d;
    if (decode_counted(decoder, m, d, rec))
      (topic == "/frames" ? rec.frames : rec.truth).push_back(std::move(d));
    return true;
  });
  const auto by_time = [](const Decoded& a, const Decoded& b) { return a.t_ns < b.t_ns; };
  std::stable_sort(rec.frames.begin(), rec.frames.end(), by_time);
  std::stable_sort(rec.truth.begin(), rec.truth.end(), by_time);
  return rec;
}

struct Pairing {
  std::uint64_t exact = 0, nearest = 0, unpaired = 0;
  std::uint64_t non_finite = 0;  // paired, but a number in either was not finite
  std::int64_t max_gap_ns = 0;
};

// The truth of `t_ns`: equal, else the nearest within kMaxPairGapNs.
template <typename Truths>
const Decoded* truth_for(const Truths& truth, std::int64_t t_ns, Pairing& p) {
  const auto it = std::lower_bound(truth.begin(), truth.end(), t_ns,
                                   [](const Decoded& d, std::int64_t t) { return d.t_ns < t; });
  const Decoded* best = nullptr;
  std::int64_t gap = std::numeric_limits<std::int64_t>::max();
  if (it != truth.end()) best = &*it, gap = it->t_ns - t_ns;
  if (it != truth.begin() && t_ns - std::prev(it)->t_ns < gap)
    best = &*std::prev(it), gap = t_ns - std::prev(it)->t_ns;
  if (!best || gap > kMaxPairGapNs) {
    ++p.unpaired;
    return nullptr;
  }
  if (gap == 0) {
    ++p.exact;
  } else {
    ++p.nearest;
    p.max_gap_ns = std::max(p.max_gap_ns, gap);
  }
  return best;
}

// What the score's start depends on, read first (a pass of its own: the
// last calibration in /events sets it, and the frames after it are scored
// as they come in the second pass).
struct Outline {
  std::uint64_t first_ns = 0;  ///< the recording's first message, CLOCK_MONOTONIC
  std::optional<std::int64_t> calibration_end_ns;
  std::string calibration_plan;
};

Outline outline(const mcap::Reader& r, std::int64_t offset) {
  Outline o;
  bool any = false;
  r.for_each_message(mcap::Order::log_time, [&](const mcap::MessageRef& m) {
    const auto t = static_cast<std::uint64_t>(static_cast<std::int64_t>(m.log_time) - offset);
    if (!any) o.first_ns = t;
    any = true;
    if (!m.channel || m.channel->topic != "/events") return true;
    std::string why;
    if (const auto plan = sim::calibration_event_plan(m.channel->message_encoding, m.data, why)) {
      // The last calibration wins: it replaced what came before.
      o.calibration_end_ns = static_cast<std::int64_t>(t) +
                             static_cast<std::int64_t>(std::llround(plan->duration_s() * 1e9));
      o.calibration_plan = plan->name;
    }
    return true;
  });
  return o;
}

// The score of the frames from `start_ns` on, paired with their truth as
// both arrive (in time order; what read() and the loop in run_accuracy
// compute from everything held, holding a few frames). A frame is scored
// once a truth at or after its time has arrived (the pairing cannot change
// after that), or at the end; truths no later frame can pair with go.
struct StreamScore {
  std::int64_t start_ns = 0;
  fusion::AccuracyScore score;
  Pairing pairing;
  std::int64_t last_scored = 0;
  std::optional<std::int64_t> last_frame_ns, last_truth_ns;
  bool frames = false, truths = false;
  bool in_order = true;  ///< false: frames or truths went back in time (scored by the fallback)
  std::deque<Decoded> truth, waiting;

  void prune(std::int64_t t_ns) {
    while (truth.size() >= 2 && truth[1].t_ns < t_ns) truth.pop_front();
  }
  void drain(bool all) {
    while (!waiting.empty() && (all || (last_truth_ns && *last_truth_ns >= waiting.front().t_ns))) {
      const Decoded& f = waiting.front();
      if (const Decoded* t = truth_for(truth, f.t_ns, pairing)) {
        if (!f.finite || !t->finite) {
          ++pairing.non_finite;
        } else {
          score.add(f.frame, t->frame);
          last_scored = f.t_ns;
        }
      }
      prune(f.t_ns);
      waiting.pop_front();
    }
  }
  void add_truth(Decoded d) {
    if (last_truth_ns && d.t_ns < *last_truth_ns) in_order = false;
    last_truth_ns = d.t_ns;
    truths = true;
    truth.push_back(std::move(d));
    drain(false);
  }
  void add_frame(Decoded d) {
    if (last_frame_ns && d.t_ns < *last_frame_ns) in_order = false;
    last_frame_ns = d.t_ns;
    frames = true;
    if (d.t_ns < start_ns) {
      if (waiting.empty()) prune(d.t_ns);
      return;
    }
    waiting.push_back(std::move(d));
    drain(false);
  }
};

std::string fixed(double v, int digits) {
  if (!std::isfinite(v)) return "-";
  std::ostringstream s;
  s << std::fixed << std::setprecision(digits) << v;
  return s.str();
}

struct Span {
  std::int64_t start_ns = 0;
  std::string why;  // what the start is
};

void print_text(std::ostream& out, const std::string& file, const Span& span, const Recording& rec,
                const Pairing& pairing, const fusion::AccuracyReport& r, double from_s,
                double to_s) {
  out << file << ": " << r.frames << " frame pairs from " << fixed(from_s, 3) << " s (" << span.why
      << ") to " << fixed(to_s, 3) << " s\n";
  if (pairing.nearest == 0) {
    out << "paired by equal t_ns";
  } else {
    out << "paired by nearest t_ns (" << pairing.exact << " equal, " << pairing.nearest
        << " nearest, largest gap " << fixed(static_cast<double>(pairing.max_gap_ns) * 1e-6, 3)
        << " ms)";
  }
  const std::uint64_t non_finite = pairing.non_finite + r.non_finite;
  out << "; left out: " << pairing.unpaired << " without truth, " << non_finite << " non-finite, "
      << rec.incomplete << " incomplete, " << rec.undecodable << " undecodable\n";
  if (!rec.first_problem.empty()) out << "first left out: " << rec.first_problem << "\n";
  out << "\n"
      << std::left << std::setw(26) << "joint" << std::right << std::setw(9) << "RMSE °"
      << std::setw(10) << "offset °" << std::setw(13) << "ω RMSE °/s" << std::setw(15)
      << "true ω °/s"
      << "\n";
  const auto row = [&](const fusion::JointAccuracy& a, std::string_view mark) {
    out << std::left << std::setw(26)
        << (std::string(skel::joint_name(a.joint)) + std::string(mark)) << std::right
        << std::setw(8) << fixed(a.rmse * kDeg, 2) << std::setw(10) << fixed(a.offset * kDeg, 2)
        << std::setw(12) << fixed(a.velocity_rmse * kDeg, 2) << std::setw(13)
        << fixed(a.true_rms_speed * kDeg, 1) << "\n";
  };
  for (const auto& a : r.arm) {
    const bool upper = a.joint == skel::joint(skel::BodyJoint::left_upper_arm) ||
                       a.joint == skel::joint(skel::BodyJoint::right_upper_arm);
    row(a, upper ? " *" : "");
  }
  std::string still;
  std::size_t still_n = 0;
  for (const auto& a : r.fingers) {
    if (a.moving) {
      row(a, "");
    } else {
      still += (still_n++ ? ", " : "") + std::string(skel::joint_name(a.joint));
    }
  }
  out << "* relative to the chest (the clavicle has no sensor; its shrug counts once)\n\n";
  out << std::left << std::setw(26) << "arm mean (6 joints)" << std::right << std::setw(8)
      << fixed(r.arm_rmse * kDeg, 2) << std::setw(22) << fixed(r.arm_velocity_rmse * kDeg, 2)
      << "\n";
  out << std::left << std::setw(26)
      << ("finger mean (" + std::to_string(r.moving_fingers) + " moving)") << std::right
      << std::setw(8) << fixed(r.finger_rmse * kDeg, 2) << std::setw(22)
      << fixed(r.finger_velocity_rmse * kDeg, 2) << "\n";
  out << "hand position RMSE (hips frame): left " << fixed(r.hand_position_rmse[0] * 1e3, 1)
      << " mm, right " << fixed(r.hand_position_rmse[1] * 1e3, 1) << " mm\n";
  if (still_n > 0) {
    out << "still (true RMS speed <= " << fixed(fusion::kMovingSpeed * kDeg, 0)
        << " °/s, not in the finger mean): " << still_n << " joints: " << still << "\n";
  }
}

void print_json(std::ostream& out, const std::string& file, const Span& span, const Recording& rec,
                const Pairing& pairing, const fusion::AccuracyReport& r, double from_s,
                double to_s) {
  using Json = nlohmann::ordered_json;
  Json joints = Json::object();
  const auto add_joint = [&](const fusion::JointAccuracy& a) {
    joints[std::string(skel::joint_name(a.joint))] = {
        {"rmse_deg", a.rmse * kDeg},
        {"offset_deg", a.offset * kDeg},
        {"velocity_rmse_dps", a.velocity_rmse * kDeg},
        {"true_rms_speed_dps", a.true_rms_speed * kDeg},
        {"moving", a.moving}};
  };
  for (const auto& a : r.arm) add_joint(a);
  for (const auto& a : r.fingers) add_joint(a);
  const Json j = {{"file", file},
                  {"from_s", from_s},
                  {"to_s", to_s},
                  {"from", span.why},
                  {"frames", r.frames},
                  {"paired_exact", pairing.exact},
                  {"paired_nearest", pairing.nearest},
                  {"max_pair_gap_ms", static_cast<double>(pairing.max_gap_ns) * 1e-6},
                  {"unpaired", pairing.unpaired},
                  {"non_finite", pairing.non_finite + r.non_finite},
                  {"incomplete", rec.incomplete},
                  {"undecodable", rec.undecodable},
                  {"arm_rmse_deg", r.arm_rmse * kDeg},
                  {"finger_rmse_deg", r.finger_rmse * kDeg},
                  {"arm_velocity_rmse_dps", r.arm_velocity_rmse * kDeg},
                  {"finger_velocity_rmse_dps", r.finger_velocity_rmse * kDeg},
                  {"moving_fingers", r.moving_fingers},
                  {"moving_threshold_dps", fusion::kMovingSpeed * kDeg},
                  {"hand_position_rmse_mm",
                   {{"left_wrist", r.hand_position_rmse[0] * 1e3},
                    {"right_wrist", r.hand_position_rmse[1] * 1e3}}},
                  {"joints", std::move(joints)}};
  // Non-finite scores (nothing scored) print as null rather than invalid JSON.
  out << j.dump(-1, ' ', false, Json::error_handler_t::replace) << "\n";
}

}  // namespace

int run_accuracy(const AccuracyOptions& o, std::ostream& out, std::ostream& err) {
  // Streaming (constant memory): read twice, the calibration's end first.
  mcap::ReaderOptions ro;
  ro.streaming = true;
  const mcap::Reader reader = mcap::Reader::open_file(o.input, ro);
  if (!reader.readable()) {
    err << o.input << ": not a readable MCAP file: " << reader.first_error() << "\n";
    return 1;
  }
  // Scores from part of a session would read as the whole one's. A
  // streaming reader finds damage inside chunks as it reads them: asked
  // again after the first pass, which read them all.
  const auto damaged = [&] {
    err << o.input << ": damaged recording (" << reader.error_count()
        << " problem(s); first: " << reader.first_error()
        << "); `demtrack recover` rebuilds a cut recording\n";
    return 1;
  };
  if (!reader.ok()) return damaged();
  // Log times are wall-clock; frames and events carry CLOCK_MONOTONIC.
  std::string clock_error;
  const std::int64_t offset =
      mcap::read_clock(reader, clock_error).value_or(mcap::ClockMapping{}).offset_ns();
  const Outline ol = outline(reader, offset);
  if (!reader.ok()) return damaged();
  Span span;
  const auto first = static_cast<std::int64_t>(ol.first_ns);
  if (o.from_s) {
    span.start_ns = first + static_cast<std::int64_t>(std::llround(*o.from_s * 1e9));
    span.why = "--from";
  } else if (ol.calibration_end_ns) {
    span.start_ns = *ol.calibration_end_ns;
    span.why = "end of the '" + ol.calibration_plan + "' calibration in /events";
  } else {
    span.start_ns = first;
    span.why = "no calibration in /events: the recording's start";
  }
  // Second pass: the frames scored as they come.
  Recording rec;  // its counts; frames and truth only if the fallback runs
  StreamScore streamed;
  streamed.start_ns = span.start_ns;
  streamed.last_scored = span.start_ns;
  {
    FrameDecoder decoder;
    reader.for_each_message(mcap::Order::log_time, [&](const mcap::MessageRef& m) {
      if (!m.channel) return true;
      const std::string& topic = m.channel->topic;
      if (topic != "/frames" && topic != "/ground_truth") return true;
      Decoded d;
      if (!decode_counted(decoder, m, d, rec)) return true;
      if (topic == "/frames") {
        streamed.add_frame(std::move(d));
      } else {
        streamed.add_truth(std::move(d));
      }
      return streamed.in_order;
    });
    streamed.drain(true);
  }
  fusion::AccuracyScore fallback_score;
  Pairing fallback_pairing;
  std::int64_t last_scored = streamed.last_scored;
  std::int64_t last_frame_ns = streamed.last_frame_ns.value_or(0);
  bool no_truth = !streamed.truths;
  bool no_frames = !streamed.frames;
  if (!streamed.in_order) {
    // Another recorder's frames out of time order: everything held and
    // sorted, as before streaming.
    rec = read(reader);
    no_truth = rec.truth.empty();
    no_frames = rec.frames.empty();
    last_scored = span.start_ns;
    for (const Decoded& f : rec.frames) {
      if (f.t_ns < span.start_ns) continue;
      if (const Decoded* t = truth_for(rec.truth, f.t_ns, fallback_pairing)) {
        // Counted here rather than by the score: a non-finite number the score
        // does not use (a linear velocity) still says the frame is broken.
        if (!f.finite || !t->finite) {
          ++fallback_pairing.non_finite;
          continue;
        }
        fallback_score.add(f.frame, t->frame);
        last_scored = f.t_ns;
      }
    }
    if (!rec.frames.empty()) last_frame_ns = rec.frames.back().t_ns;
  }
  if (no_truth || no_frames) {
    err << o.input << ": nothing to score: "
        << (no_truth ? "no readable /ground_truth (not a simulated session?)"
                     : "no readable /frames")
        << (rec.first_problem.empty() ? "" : "; " + rec.first_problem) << "\n";
    return 2;
  }
  const fusion::AccuracyScore& score = streamed.in_order ? streamed.score : fallback_score;
  const Pairing& pairing = streamed.in_order ? streamed.pairing : fallback_pairing;
  const fusion::AccuracyReport report = score.report();
  const double from_s = static_cast<double>(span.start_ns - first) * 1e-9;
  const double to_s = static_cast<double>(last_scored - first) * 1e-9;
  if (report.frames == 0) {
    err << o.input << ": nothing to score: no frame pair from " << fixed(from_s, 3) << " s ("
        << span.why << "); the frames end at "
        << fixed(static_cast<double>(last_frame_ns - first) * 1e-9, 3) << " s\n";
    return 2;
  }
  if (o.json) {
    print_json(out, o.input, span, rec, pairing, report, from_s, to_s);
  } else {
    print_text(out, o.input, span, rec, pairing, report, from_s, to_s);
  }
  return 0;
}

void add_accuracy_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<AccuracyOptions>();
  CLI::App* cmd = app.add_subcommand(
      "accuracy",
      "Score a recording's fused /frames against its /ground_truth (a `demtrack sim` "
      "session): per-joint orientation and angular-velocity RMSE, hand positions");
  cmd->add_option("FILE", opts->input, "MCAP recording with /frames and /ground_truth")->required();
  cmd->add_flag("--json", opts->json, "one JSON object instead of the table");
  cmd->add_option("--from", opts->from_s,
                  "score from S seconds after the recording's start (default: the end of "
                  "its calibration)")
      ->check(CLI::Range(0.0, 1e6));
  cmd->footer(
      "Exit codes: 0 scored; 1 the file cannot be read (missing, not MCAP, truncated or "
      "damaged); 2 nothing to score (no /ground_truth or /frames, or no pair after the start).");
  cmd->callback([opts, &exit_code] { exit_code = run_accuracy(*opts, std::cout, std::cerr); });
}

}  // namespace demtrack::daemon
