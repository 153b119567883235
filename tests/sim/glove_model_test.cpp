#include "sim/devices/glove_model.hpp"

#include <gtest/gtest.h>

namespace demtrack::sim {
namespace {

GloveErrors perfect() {
  GloveErrors e;
  e.gain_spread = e.offset_spread = e.nonlinearity = e.hysteresis = e.cross_talk = e.noise = 0;
  e.dropout = 0;
  return e;
}

anat::HandAngles index_flexed(double mcp) {
  anat::HandAngles h;
  h.fingers[0].mcp_flexion = mcp;
  return h;
}

double index_near(GloveModel& g, double mcp) {
  const auto r = g.read(index_flexed(mcp), {});
  EXPECT_TRUE(r.has_value());
  return (*r)[static_cast<std::size_t>(GloveSensor::index_near)];
}

TEST(GloveModel, PerfectSensorIsLinearOverItsSpan) {
  GloveModel g(glove_5dt_14_sensors(), perfect(), 1);
  const fusion::SensorSpan span = fusion::nominal_span(GloveSensor::index_near);
  EXPECT_NEAR(index_near(g, span.at_zero), 0.0, 1.0 / 4095);
  EXPECT_NEAR(index_near(g, span.at_full), 1.0, 1.0 / 4095);
  EXPECT_NEAR(index_near(g, (span.at_zero + span.at_full) / 2), 0.5, 1.0 / 4095);
  // Quantized to 12 bits.
  const double v = index_near(g, 0.4321);
  EXPECT_DOUBLE_EQ(v * 4095, std::round(v * 4095));
}

TEST(GloveModel, HysteresisMakesTheOutputDependOnDirection) {
  GloveErrors e = perfect();
  e.hysteresis = 0.02;
  GloveModel g(glove_5dt_14_sensors(), e, 2);
  index_near(g, 0.0);
  const double rising = index_near(g, 0.9);
  index_near(g, 1.8);
  const double falling = index_near(g, 0.9);
  EXPECT_NEAR(falling - rising, 2 * 0.02, 2.0 / 4095);
}

TEST(GloveModel, CrossTalkLeaksTheNeighbour) {
  GloveErrors e = perfect();
  e.cross_talk = 0.1;
  GloveModel g(glove_5dt_14_sensors(), e, 3);
  anat::HandAngles h;
  const auto base = g.read(h, {});
  h.fingers[0].spread = 0.3;  // index–middle abduction is index_near's neighbour
  h.fingers[1].spread = -0.2;
  const auto leaked = g.read(h, {});
  const auto i = static_cast<std::size_t>(GloveSensor::index_near);
  EXPECT_GT((*leaked)[i], (*base)[i] + 0.02);
}

TEST(GloveModel, FiveSensorGloveHasOnlyTheNearSensors) {
  GloveModel g(glove_5dt_5_sensors(), GloveErrors{}, 4);
  anat::HandAngles h = index_flexed(1.0);
  h.fingers[0].pip_flexion = 1.0;
  const auto r = g.read(h, {});
  ASSERT_TRUE(r.has_value());
  EXPECT_EQ((*r)[static_cast<std::size_t>(GloveSensor::index_far)], 0.0);
  EXPECT_GT((*r)[static_cast<std::size_t>(GloveSensor::index_near)], 0.3);
  EXPECT_EQ(glove_5dt_5_sensors().count(), 5u);
  EXPECT_EQ(glove_5dt_14_sensors().count(), 14u);
}

TEST(GloveModel, PerGloveVariationDiffersBySeedAndRepeatsForTheSame) {
  GloveModel a(glove_5dt_14_sensors(), GloveErrors{}, 5),
      b(glove_5dt_14_sensors(), GloveErrors{}, 5), c(glove_5dt_14_sensors(), GloveErrors{}, 6);
  int same = 0;
  for (int k = 0; k < 50; ++k) {
    const anat::HandAngles h = index_flexed(0.03 * k);
    const auto ra = a.read(h, {}), rb = b.read(h, {}), rc = c.read(h, {});
    ASSERT_EQ(ra.has_value(), rb.has_value());
    if (ra) {
      EXPECT_EQ(*ra, *rb);
    }
    if (ra && rc && *ra == *rc) ++same;
  }
  EXPECT_LT(same, 5);
}

}  // namespace
}  // namespace demtrack::sim
