#include "sim/trainee/trainee_pipeline_config.hpp"

namespace demtrack::sim {

std::vector<PipelineDevice> trainee_pipeline_devices(const SimulatedTrainee& trainee) {
  std::vector<PipelineDevice> out;
  const auto& specs = trainee.devices();
  out.reserve(specs.size());
  for (std::size_t i = 0; i < specs.size(); ++i) {
    const SimDeviceSpec& spec = specs[i];
    PipelineDevice d;
    d.slot = spec.slot;
    d.profile = trainee.profile(i);
    // The spec places the IMU; the profile's segment is only its default.
    if (!spec.segment.empty() && !d.profile.imus.empty()) d.profile.imus[0].segment = spec.segment;
    d.report_descriptor = trainee.report_descriptor(i);
    out.push_back(std::move(d));
  }
  return out;
}

PipelineConfig trainee_pipeline_config(const SimulatedTrainee& trainee,
                                       std::int64_t output_period_ns) {
  PipelineConfig c;
  c.body = trainee.config().body;
  c.devices = trainee_pipeline_devices(trainee);
  c.output_period_ns = output_period_ns;
  return c;
}

}  // namespace demtrack::sim
