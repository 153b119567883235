// The pipeline configuration inside a recording, so a session replays
// without the original files: what record_pipeline() writes and
// read_pipeline() reads back.
//
// Stored as (all under the recording's conventions, sim/recording/recording.hpp):
//   metadata "demtrack.pipeline"   key → value text (numbers printed with the
//                                  shortest round-trip form, so they read back
//                                  bit-identical):
//     version                      "1"
//     output_period_ns             integer ns
//     output_delay_ns              integer ns; absent in recordings made
//                                  before it existed, which replay as
//                                  made: 0
//     joint_limits                 "true" / "false"
//     joint_heading                "true" / "false"; absent in recordings
//                                  made before it existed, which replay
//                                  as made: "false"
//     degrade.hold_ns, degrade.decay_ns
//     body.height, body.shoulder_width, body.upper_arm, body.forearm,
//     body.hand_length, body.hand_breadth      m (optional ones only when set)
//     slots                        number of slots N
//     slot.<i>.name                slot name (i = 0 … N−1, configuration order)
//     slot.<i>.profile             profile name
//     slot.<i>.device_id           the device attached at the start ("" = none)
//     slot.<i>.imu.<k>.segment     overrides as applied: every IMU channel's
//     slot.<i>.imu.<k>.axes        segment and axis map ("x=-y, y=x, z=z")
//     calibration.imus             when a body calibration was in force: count M
//     calibration.<m>              "qx qy qz qw heading calibrated(0/1)"
//   attachment "profiles/<name>.toml"   the profile's TOML text, one per profile
//   attachment "descriptors/<slot>.bin" the HID report descriptor of a slot
//
// Calibration runs are /events with source "calibration" and message
// "start <plan>", <plan> the plan's name (fusion::CalibrationPlan::name:
// "standard", "two-pose", "full", each optionally "+functional"); the
// event's log time is the plan's start, in the pipeline clock. This is the one convention
// recorders and replay share (calibration_event_message() /
// parse_calibration_event()).
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "devices/pipeline/pipeline.hpp"
#include "fusion/calibration_procedure.hpp"
#include "sim/mcap/mcap_reader.hpp"
#include "sim/recording/recording.hpp"

namespace demtrack::sim {

inline constexpr std::string_view kPipelineMetadata = "demtrack.pipeline";
inline constexpr std::string_view kProfileAttachmentPrefix = "profiles/";
inline constexpr std::string_view kDescriptorAttachmentPrefix = "descriptors/";
inline constexpr std::string_view kCalibrationEventSource = "calibration";

/// "start <plan.name>" ("start standard", "start full+functional", ...);
/// nullopt for a plan without a name (built by hand: a replay could not
/// run it again).
std::optional<std::string> calibration_event_message(const fusion::CalibrationPlan& plan);
/// The plan a calibration event's message names; nullopt (with `error`)
/// for anything but "start <a known plan name>".
std::optional<fusion::CalibrationPlan> parse_calibration_event(std::string_view message,
                                                               std::string& error);

/// The plan an /events message of `message_encoding` (recording.hpp's
/// decode_event) starts: nullopt with `error` empty for another source's
/// event or an undecodable one, nullopt with `error` set for a calibration
/// event whose message does not name a plan.
std::optional<fusion::CalibrationPlan> calibration_event_plan(std::string_view message_encoding,
                                                              std::span<const std::uint8_t> event,
                                                              std::string& error);

/// A pipeline as a recording holds it.
struct RecordedPipeline {
  PipelineConfig config;
  /// slot → the stable id of the device attached to it at the start.
  std::map<std::string, std::string> attached;
};

/// Writes `config` into `recorder` at log time `t_ns` (metadata,
/// profile and descriptor attachments). `attached`: slot → device id.
/// `profile_texts`: profile name → TOML text, for profiles whose file
/// (DeviceProfile::file) cannot be read; a text given here wins over the
/// file. False with `error` (naming the slot) when a profile's text is
/// missing, names clash, or the recorder refused a record.
bool record_pipeline(mcap::Recorder& recorder, const PipelineConfig& config,
                     const std::map<std::string, std::string>& attached,
                     const std::map<std::string, std::string>& profile_texts, std::int64_t t_ns,
                     std::string& error);

/// Reads the configuration back: parses every slot's profile from its
/// attachment (relative paths inside resolve against the profile's
/// original file name), applies the recorded overrides and descriptors.
/// nullopt with `error` ("demtrack.pipeline: slot 2 'left_glove': …") when
/// the metadata is missing or malformed or an attachment is missing or
/// does not parse.
std::optional<RecordedPipeline> read_pipeline(const mcap::Reader& reader, std::string& error);

/// AxisMap as profile text ("x=-y, y=x, z=z"); AxisMap::parse reads it back.
std::string axis_map_text(const AxisMap& axes);

}  // namespace demtrack::sim
