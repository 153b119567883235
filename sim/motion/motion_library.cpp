#include "sim/motion/motion_library.hpp"

#include <array>
#include <numeric>

#include "fusion/glove_calibration.hpp"

namespace demtrack::sim {
namespace {

constexpr std::array<std::string_view, kMotionKindCount> kNames = {
    "idle",           "reach_and_grasp", "turn_wrench", "press_button", "climb_and_reach",
    "finger_tapping", "fist_and_open",   "pointing"};

using Keys = std::vector<KeyframeMotion::Key>;

// DIP follows PIP at ⅔ in every pose (the tendon coupling of the fingers).
constexpr double kDip = 2.0 / 3.0;

anat::HandAngles open_hand() { return fusion::reference_hand(fusion::HandCalibrationPose::open); }
anat::HandAngles fist() { return fusion::reference_hand(fusion::HandCalibrationPose::fist); }

anat::HandAngles grasp(double aperture) {  // cylindrical grip, aperture 0 (closed) .. 1 (open)
  anat::HandAngles h;
  h.thumb = {0.5 - 0.3 * aperture, 0.5, 0.4 - 0.3 * aperture, 0.3 - 0.2 * aperture};
  for (auto& f : h.fingers) {
    const double pip = 1.2 - 0.8 * aperture;
    f = {1.0 - 0.6 * aperture, pip, pip * kDip, 0.0};
  }
  return h;
}

anat::HandAngles pointing_hand() {
  anat::HandAngles h = fist();
  h.fingers[0] = {0.05, 0.05, 0.05 * kDip, 0.0};
  return h;
}

struct Builder {
  Rng& rng;
  Keys keys;
  double t = 0;
  double time_scale;
  double amp;

  explicit Builder(Rng& r) : rng(r), time_scale(r.uniform(0.75, 1.25)), amp(r.uniform(0.8, 1.2)) {
    keys.push_back({0.0, neutral_pose()});
  }
  // Appends a key `dt` seconds (scaled) after the previous one.
  void key(double dt, const BodyAngles& a) {
    t += dt * time_scale;
    keys.push_back({t, a});
  }
  double a(double v) const { return v * amp; }
};

std::size_t pick_side(Rng& rng) { return rng.uniform() < 0.7 ? 1 : 0; }  // mostly right-handed

std::unique_ptr<KeyframeMotion> finish(Builder& b, std::string_view name) {
  b.key(0.8, neutral_pose());
  Sway sway{b.rng.uniform(0.005, 0.015), b.rng.uniform(0.2, 0.5), b.rng.uniform(0, 6.28)};
  return std::make_unique<KeyframeMotion>(std::string(name), std::move(b.keys), sway);
}

std::unique_ptr<KeyframeMotion> idle(Rng& rng) {
  Builder b(rng);
  BodyAngles p = neutral_pose();
  p.spine.twist = b.a(0.1);
  b.key(1.5, p);
  p.spine.twist = -b.a(0.1);
  b.key(1.5, p);
  return finish(b, "idle");
}

std::unique_ptr<KeyframeMotion> reach_and_grasp(Rng& rng) {
  Builder b(rng);
  const std::size_t s = pick_side(rng);
  BodyAngles p = neutral_pose();
  p.arms[s] = {0.05, b.a(-0.25), b.a(1.35), 0.0, b.a(0.35), b.a(0.6), 0.1, 0.0};
  p.hands[s] = grasp(1.0);
  p.spine.flexion = b.a(0.15);
  b.key(0.9, p);
  p.hands[s] = grasp(0.0);
  b.key(0.5, p);
  p.arms[s] = {0.0, b.a(-0.9), b.a(0.9), 0.2, b.a(1.6), b.a(0.9), -0.1, 0.1};
  p.spine.flexion = 0.0;
  b.key(0.9, p);
  b.key(0.6, p);
  p.hands[s] = grasp(1.0);
  b.key(0.4, p);
  return finish(b, "reach_and_grasp");
}

std::unique_ptr<KeyframeMotion> turn_wrench(Rng& rng) {
  Builder b(rng);
  const std::size_t s = pick_side(rng);
  BodyAngles p = neutral_pose();
  p.arms[s] = {0.0, b.a(-0.6), b.a(1.2), 0.1, b.a(1.3), 0.0, 0.0, 0.0};
  p.hands[s] = grasp(0.05);
  b.key(0.9, p);
  const int turns = 2 + static_cast<int>(rng.uniform(0, 3));
  for (int i = 0; i < turns; ++i) {
    p.arms[s].forearm_twist = b.a(0.9);
    p.arms[s].wrist_deviation = b.a(0.2);
    b.key(0.6, p);
    p.arms[s].forearm_twist = b.a(-0.5);
    p.arms[s].wrist_deviation = b.a(-0.1);
    b.key(0.5, p);
  }
  return finish(b, "turn_wrench");
}

std::unique_ptr<KeyframeMotion> press_button(Rng& rng) {
  Builder b(rng);
  const std::size_t s = pick_side(rng);
  BodyAngles p = neutral_pose();
  const double height = rng.uniform(-0.3, 0.2);
  p.arms[s] = {0.0, height, b.a(1.3), 0.0, b.a(0.6), b.a(0.3), 0.0, 0.0};
  p.hands[s] = pointing_hand();
  b.key(0.9, p);
  for (int i = 0; i < 3; ++i) {
    p.arms[s].elbow_flexion = b.a(0.3);
    p.arms[s].wrist_flexion = b.a(0.25);
    b.key(0.25, p);
    p.arms[s].elbow_flexion = b.a(0.6);
    p.arms[s].wrist_flexion = 0.0;
    b.key(0.3, p);
  }
  return finish(b, "press_button");
}

std::unique_ptr<KeyframeMotion> climb_and_reach(Rng& rng) {
  Builder b(rng);
  BodyAngles p = neutral_pose();
  for (int step = 0; step < 2; ++step) {
    const std::size_t s = static_cast<std::size_t>(step % 2);
    p.arms[s] = {0.2, b.a(1.1), b.a(1.0), 0.3, b.a(0.4), b.a(0.4), 0.0, 0.0};
    p.hands[s] = grasp(1.0);
    p.spine.flexion = b.a(-0.1);
    p.spine.lateral = s == 1 ? 0.08 : -0.08;
    b.key(1.0, p);
    p.hands[s] = grasp(0.0);
    b.key(0.4, p);
    p.root_position.z() += b.a(0.2);  // step up, pulling on the support
    p.arms[s].elbow_flexion = b.a(1.0);
    p.arms[s].elevation = b.a(0.6);
    b.key(0.9, p);
  }
  p.spine = {};
  p.arms = neutral_pose().arms;
  p.hands = neutral_pose().hands;
  b.key(1.0, p);
  p.root_position.z() = neutral_pose().root_position.z();  // step back down
  b.key(0.9, p);
  return finish(b, "climb_and_reach");
}

std::unique_ptr<KeyframeMotion> finger_tapping(Rng& rng) {
  Builder b(rng);
  const std::size_t s = pick_side(rng);
  BodyAngles p = neutral_pose();
  p.arms[s] = {0.0, b.a(-0.7), b.a(1.0), 0.0, b.a(1.4), 0.0, 0.0, 0.0};
  p.hands[s] = open_hand();
  b.key(0.8, p);
  for (int round = 0; round < 2; ++round) {
    for (std::size_t f = 0; f < 4; ++f) {
      p.hands[s].fingers[f] = {b.a(0.9), b.a(0.9), b.a(0.9) * kDip, 0.0};
      b.key(0.15, p);
      p.hands[s].fingers[f] = open_hand().fingers[f];
      b.key(0.15, p);
    }
  }
  return finish(b, "finger_tapping");
}

std::unique_ptr<KeyframeMotion> fist_and_open(Rng& rng) {
  Builder b(rng);
  BodyAngles p = neutral_pose();
  for (auto& arm : p.arms) arm = {0.0, b.a(-0.8), b.a(0.9), 0.0, b.a(1.3), 0.0, 0.0, 0.0};
  b.key(0.8, p);
  for (int i = 0; i < 2; ++i) {
    p.hands = {fist(), fist()};
    b.key(0.5, p);
    p.hands = {open_hand(), open_hand()};
    b.key(0.5, p);
    for (auto& h : p.hands) {
      for (std::size_t f = 0; f < 4; ++f)
        h.fingers[f].spread = b.a(0.2 * (1.5 - static_cast<double>(f)));
      h.thumb.cmc_abduction = b.a(0.8);
    }
    b.key(0.4, p);
  }
  return finish(b, "fist_and_open");
}

std::unique_ptr<KeyframeMotion> pointing(Rng& rng) {
  Builder b(rng);
  const std::size_t s = pick_side(rng);
  BodyAngles p = neutral_pose();
  p.arms[s] = {0.0, rng.uniform(-0.4, 0.5), rng.uniform(0.4, 1.5), 0.0, b.a(0.1), b.a(0.2), 0.0,
               0.0};
  p.hands[s] = pointing_hand();
  b.key(1.0, p);
  b.key(1.0, p);
  return finish(b, "pointing");
}

}  // namespace

std::string_view to_string(MotionKind k) { return kNames[static_cast<std::size_t>(k)]; }

std::optional<MotionKind> motion_kind_from_string(std::string_view name) {
  for (std::size_t i = 0; i < kNames.size(); ++i) {
    if (kNames[i] == name) return static_cast<MotionKind>(i);
  }
  return std::nullopt;
}

std::unique_ptr<KeyframeMotion> make_motion(MotionKind kind, Rng& rng) {
  switch (kind) {
    case MotionKind::idle: return idle(rng);
    case MotionKind::reach_and_grasp: return reach_and_grasp(rng);
    case MotionKind::turn_wrench: return turn_wrench(rng);
    case MotionKind::press_button: return press_button(rng);
    case MotionKind::climb_and_reach: return climb_and_reach(rng);
    case MotionKind::finger_tapping: return finger_tapping(rng);
    case MotionKind::fist_and_open: return fist_and_open(rng);
    case MotionKind::pointing: return pointing(rng);
  }
  return idle(rng);
}

std::unique_ptr<Session> make_session(std::uint64_t seed, double duration_s) {
  Rng rng(seed);
  auto session = std::make_unique<Session>();
  std::array<std::size_t, kMotionKindCount> order{};
  std::size_t next = kMotionKindCount;
  while (session->duration() < duration_s) {
    if (next == kMotionKindCount) {  // a fresh shuffled round of every kind
      std::iota(order.begin(), order.end(), std::size_t{0});
      for (std::size_t i = order.size() - 1; i > 0; --i) {
        const auto j = static_cast<std::size_t>(rng.uniform() * static_cast<double>(i + 1));
        std::swap(order[i], order[j]);
      }
      next = 0;
    }
    Rng motion_rng = rng.fork();
    session->add(make_motion(static_cast<MotionKind>(order[next++]), motion_rng),
                 rng.uniform(0.3, 0.6));
  }
  return session;
}

}  // namespace demtrack::sim
