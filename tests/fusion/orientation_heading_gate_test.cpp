// OrientationHeadingGate on its own: what it holds back and when it lets a
// persistent innovation through.
#include "fusion/orientation_heading_gate.hpp"

#include <gtest/gtest.h>

#include <numbers>

namespace demtrack::fusion {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kDt = 0.01;

OrientationFilterParams gate(double deg, double persist_s) {
  OrientationFilterParams p;
  p.mag_innovation_gate_deg = deg;
  p.mag_innovation_persist_s = persist_s;
  return p;
}

// Samples of `error` until the gate passes one; returns how many were held.
int held_before_pass(OrientationHeadingGate& g, double error, int limit) {
  for (int i = 0; i < limit; ++i) {
    if (g.pass(error, kDt)) return i;
    EXPECT_TRUE(g.holding());
  }
  return limit;
}

TEST(OrientationHeadingGate, InnovationsWithinTheGatePass) {
  OrientationHeadingGate g(gate(3.0, 3.0));
  for (const double e : {0.0, 1.0, -2.0, 2.99, -2.99}) {
    EXPECT_TRUE(g.pass(e * kDeg, kDt)) << e;
    EXPECT_FALSE(g.holding());
  }
}

TEST(OrientationHeadingGate, AnInnovationBeyondTheGateIsHeldForThePersistenceTime) {
  OrientationHeadingGate g(gate(3.0, 3.0));
  EXPECT_NEAR(held_before_pass(g, 10.0 * kDeg, 1000), 300, 1);  // 3 s of 10 ms samples
  // Let through from then on while it stays beyond the gate.
  EXPECT_TRUE(g.pass(-10.0 * kDeg, kDt));
  EXPECT_FALSE(g.holding());
}

TEST(OrientationHeadingGate, TimeWithinTheGateDrainsTheCount) {
  OrientationHeadingGate g(gate(3.0, 3.0));
  EXPECT_EQ(held_before_pass(g, 10.0 * kDeg, 200), 200);              // 2 s held
  for (int i = 0; i < 50; ++i) EXPECT_TRUE(g.pass(1.0 * kDeg, kDt));  // 0.5 s within: 1.5 s left
  EXPECT_NEAR(held_before_pass(g, 10.0 * kDeg, 1000), 150, 1);
}

TEST(OrientationHeadingGate, AnEstimateStraddlingTheGateIsNotHeldForGood) {
  // Innovations alternating just beyond and just within the gate (an
  // estimate off by about the gate, plus noise): the time beyond still adds
  // up (net 1 s per 3 s here), and the gate opens after ~9 s. A count
  // reset at every crossing would hold every one of them.
  OrientationHeadingGate g(gate(3.0, 3.0));
  int passed_beyond = 0, first_pass = -1;
  for (int i = 0; i < 2000; ++i) {
    const bool beyond = i % 3 != 0;
    if (g.pass((beyond ? 3.5 : 2.5) * kDeg, kDt) && beyond) {
      ++passed_beyond;
      if (first_pass < 0) first_pass = i;
    }
  }
  EXPECT_NEAR(first_pass, 900, 3);
  EXPECT_GT(passed_beyond, 500);  // of the 1333 beyond the gate
}

TEST(OrientationHeadingGate, ResetForgetsTheCount) {
  OrientationHeadingGate g(gate(3.0, 3.0));
  EXPECT_EQ(held_before_pass(g, 10.0 * kDeg, 250), 250);
  g.reset();
  EXPECT_FALSE(g.holding());
  EXPECT_NEAR(held_before_pass(g, 10.0 * kDeg, 1000), 300, 1);
}

TEST(OrientationHeadingGate, ZeroGateHoldsNothing) {
  OrientationHeadingGate g(gate(0.0, 3.0));
  for (int i = 0; i < 1000; ++i) ASSERT_TRUE(g.pass(90.0 * kDeg, kDt));
  OrientationHeadingGate negative(gate(-1.0, 3.0));
  EXPECT_TRUE(negative.pass(90.0 * kDeg, kDt));
}

}  // namespace
}  // namespace demtrack::fusion
