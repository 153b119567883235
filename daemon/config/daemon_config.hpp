// demtrackd's configuration as plain data: what the TOML file says after
// validation (daemon/config/config_loader.hpp parses and checks it; the file
// format is documented in daemon/config/README.md).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "daemon/outputs/output_options.hpp"
#include "daemon/view/view_options.hpp"
#include "devices/pipeline/pipeline.hpp"
#include "sim/trainee/simulated_trainee.hpp"

namespace demtrack::daemon {

/// A configured live device: how to find it, which profile decodes it.
struct LiveDeviceConfig {
  std::string slot;     ///< [[device]] name
  std::string profile;  ///< profile name (devices/profiles or profile_dirs)
  DeviceMatch match;    ///< the profile's match, narrowed by the config (serial, path, …)
  std::optional<std::string> path;  ///< USB/HID bus path ("1-2.3")
  /// IMUs: override of the profile's segment for sensor 0 (one profile,
  /// many trackers).
  std::optional<std::string> segment;
};

enum class SourceKind : std::uint8_t { simulated = 0, live, replay };

struct SimulationConfig {
  sim::TraineeConfig trainee;  ///< devices, seed, errors
  bool auto_calibrate = true;  ///< run the standard plan at start (the trainee performs it)
};

struct ReplayConfig {
  std::string file;
  double speed = 1.0;  ///< 0 = as fast as possible
  bool loop = false;
};

struct UserConfig {
  std::string name = "default";
  skel::BodyMeasurements body;
  std::optional<std::string>
      calibration_file;  ///< loaded at start and on SIGHUP, written by calibrate
};

struct FusionConfig {
  double output_rate_hz = 100;  ///< frames per second, 1 … 1000
  /// A frame for time t goes out once packets later than t + this (ns)
  /// arrive (PipelineConfig::output_delay_ns): 12 ms lets every tracker's
  /// next sample (100 Hz) arrive, so frames interpolate between samples
  /// instead of predicting past the newest one.
  std::int64_t output_delay_ns = 12'000'000;
  fusion::DegradePolicy degrade;
  bool joint_limits = true;
  bool joint_heading = true;  ///< elbows and wrists correct their IMUs' relative heading
};

struct RecordingConfig {
  bool enabled = false;
  std::string path;                  ///< file, or folder (then a timestamped name per session)
  std::string compression = "zstd";  ///< "none", "zstd", "lz4"
  bool record_samples = true;        ///< also the decoded-sample channels
  bool record_frames = true;
};

struct StatusConfig {
  std::string
      socket_path;       ///< Unix socket for the JSON status; "" = $XDG_RUNTIME_DIR/demtrackd.sock
  bool terminal = true;  ///< live view when stdout is a terminal
  double terminal_rate_hz = 4;
};

struct DaemonConfig {
  std::string file;  ///< where it was loaded from
  SourceKind source = SourceKind::simulated;
  std::vector<std::string> profile_dirs;  ///< searched before the built-in profiles
  std::vector<LiveDeviceConfig> devices;  ///< source = live
  SimulationConfig simulation;            ///< source = simulated
  ReplayConfig replay;                    ///< source = replay
  UserConfig user;
  FusionConfig fusion;
  std::vector<VmcOptions> vmc;
  std::vector<DemStreamOptions> dem_streams;
  std::vector<DdsOptions> dds;
  /// output.max_age_ms: no output sends a frame more than this behind real
  /// time (ns; 0 = no limit). After a stall the outputs resume at the
  /// present and the skipped frames are counted as stale.
  std::int64_t output_max_age_ns = 100'000'000;
  RecordingConfig recording;
  StatusConfig status;
  ViewOptions view;  ///< [view]: the live web page
};

}  // namespace demtrack::daemon
