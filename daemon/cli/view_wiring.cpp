#include "daemon/cli/view_wiring.hpp"

#include <filesystem>

#include "daemon/config/daemon_config.hpp"
#include "daemon/station/calibration_gate.hpp"
#include "daemon/station/station.hpp"
#include "daemon/view/view_messages.hpp"
#include "devices/install_location.hpp"

namespace demtrack::daemon {

namespace {

// The one-step plan behind "reset heading": an N-pose, which measures
// every IMU's heading (and mounting) again from the pose held now.
fusion::CalibrationPlan heading_reset_plan() {
  fusion::CalibrationPlan plan = fusion::CalibrationPlan::standard();
  plan.name.clear();
  std::erase_if(plan.steps, [](const fusion::CalibrationStep& s) {
    return s.kind != fusion::CalibrationStepKind::body_n_pose;
  });
  return plan;
}

}  // namespace

std::string default_view_page_dir() {
  if (const auto prefix = installed_prefix()) return *prefix + "/share/demtrack/view";
  if (const auto tree = build_source_tree()) return *tree + "/daemon/view/page";
  return "";
}

std::unique_ptr<ViewServer> start_station_view(const DaemonConfig& config, Station& station,
                                               const std::shared_ptr<CalibrationGate>& gate,
                                               std::string& error) {
  error.clear();
  if (!config.view.enabled) return nullptr;
  ViewOptions options = config.view;
  if (options.page_dir.empty()) options.page_dir = default_view_page_dir();
  const fusion::CalibrationPlan plan =
      config.simulation.trainee.calibration.value_or(fusion::CalibrationPlan::standard());
  ViewServer::Controls controls;
  controls.calibrate = [gate, plan] { return gate->start(plan, "calibration"); };
  controls.reset_heading = [gate, reset = heading_reset_plan()] {
    return gate->start(reset, "heading reset");
  };
  auto view =
      ViewServer::start(options, encode_scene(station.skeleton()), std::move(controls), error);
  if (!view) return nullptr;
  station.set_frame_observer([v = view.get()](const fusion::Frame& f) { v->offer_frame(f); });
  return view;
}

std::unique_ptr<ViewServer> start_replay_view(ViewOptions options, const skel::Skeleton& skeleton,
                                              std::string& error) {
  error.clear();
  if (!options.enabled) return nullptr;
  if (options.page_dir.empty()) options.page_dir = default_view_page_dir();
  ViewServer::Controls controls;
  controls.calibrate = [] {
    return std::string(
        "a replay plays the recording's calibration; "
        "calibrate the running demtrackd instead");
  };
  controls.reset_heading = controls.calibrate;
  return ViewServer::start(options, encode_scene(skeleton), std::move(controls), error);
}

}  // namespace demtrack::daemon
