// The pipeline configuration that decodes and fuses a simulated trainee's
// traffic: one slot per simulated device, named as the device's spec
// names it, with the profile the simulated hardware follows, the spec's
// body segment on the profile's IMU channel, and (HID Sensor devices) the
// device's report descriptor. Used wherever a simulated station is
// replayed or recorded without the daemon's configuration (benchmarks,
// golden recordings).
#pragma once

#include <cstdint>
#include <vector>

#include "devices/pipeline/pipeline.hpp"
#include "sim/trainee/simulated_trainee.hpp"

namespace demtrack::sim {

/// The trainee's devices as pipeline slots, in device order.
std::vector<PipelineDevice> trainee_pipeline_devices(const SimulatedTrainee& trainee);

/// Those slots with the trainee's body measurements, the default degrade
/// policy and joint limits, and the given output period (ns; the
/// daemon's default is 100 Hz).
PipelineConfig trainee_pipeline_config(const SimulatedTrainee& trainee,
                                       std::int64_t output_period_ns = 10'000'000);

}  // namespace demtrack::sim
