// The user's calibration on disk: a TOML file that restores a station's
// tracking without repeating the calibration — the BodyCalibration of
// every IMU binding (by slot name and sensor, so it survives re-plugging),
// both gloves' GloveCalibration (its own serialize() text), the user's
// name and body measurements, a format version and the time written.
//
//   format_version = 1
//   user = "alice"
//   written = "2026-12-13T06:30:00Z"        # UTC, ISO 8601
//   [body]
//   height = 1.75                           # m; optional: shoulder_width,
//                                           # upper_arm, forearm, hand_length, hand_breadth
//   [[imu]]
//   slot = "right_forearm_imu"              # the binding's device id (pipeline slot)
//   sensor = 0
//   segment_to_sensor = [w, x, y, z]        # unit quaternion: segment-frame → sensor-frame vectors
//   heading = 0.25                          # rad in [−π, π]: the sensor earth frame's yaw relative
//   to W calibrated = true [glove.right]                           # and/or [glove.left]
//   calibration = """
//   thumb_near coupling=0 0:0.1 1:1.3 ...   # GloveCalibration::serialize()
//   """
//
// Loading is strict (as device profiles are): unknown keys, wrong types,
// a missing key, a non-unit quaternion, NaN or infinite numbers, an
// unsupported version, implausible body measurements, duplicate IMU
// entries and, when checked against a configuration, bindings that do not
// exist are errors naming the file, line, column and key. Saving writes a
// temporary file in the same folder, flushes it and renames it over the
// target, so a crash leaves either the old file or the new one.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "devices/profiles/device_profile.hpp"
#include "fusion/fuser.hpp"
#include "fusion/glove_calibration.hpp"
#include "fusion/skeleton.hpp"

namespace demtrack {

inline constexpr int kCalibrationFormatVersion = 1;

/// Errors carry file, line, column and key exactly as profile errors do.
using CalibrationFileError = ProfileError;

struct UserCalibration {
  int format_version = kCalibrationFormatVersion;
  std::string user;
  std::string written;  ///< UTC "YYYY-MM-DDTHH:MM:SSZ"; save_calibration() fills it when empty
  skel::BodyMeasurements body;
  struct Imu {
    std::string slot;  ///< fusion::ImuBinding::device_id (the pipeline slot)
    std::uint8_t sensor = 0;
    fusion::BodyCalibration::Imu calibration;
  };
  std::vector<Imu> imus;
  /// [left, right]; nullopt: that glove was not calibrated.
  std::array<std::optional<fusion::GloveCalibration>, 2> gloves;
};

/// What a fuser holds now, under `user`.
UserCalibration capture_calibration(const fusion::Fuser& fuser, std::string user);

/// The BodyCalibration for `bindings` (in their order): each binding gets
/// the file's entry for its slot and sensor; bindings without an entry
/// stay uncalibrated. Entries naming no binding are an error (the file
/// belongs to another station layout): nullopt with `error` naming them.
std::optional<fusion::BodyCalibration> body_calibration_for(
    const UserCalibration& c, const std::vector<fusion::ImuBinding>& bindings, std::string* error);

/// Installs the file's body and glove calibrations into a fuser (whose
/// bindings must all be known to the file, see body_calibration_for).
std::optional<std::string> apply_calibration(const UserCalibration& c, fusion::Fuser& fuser);

/// The file's text (numbers with 17 significant digits: loading gives
/// back bit-identical values). Precondition: every number is finite.
std::string format_calibration(const UserCalibration& c);

struct CalibrationLoadResult {
  std::optional<UserCalibration> calibration;  ///< set exactly when errors is empty
  std::vector<CalibrationFileError> errors;
};

/// Parses calibration text; `file` names it in errors. With `bindings`,
/// IMU entries must name one of them.
CalibrationLoadResult parse_calibration(std::string_view text, const std::string& file,
                                        const std::vector<fusion::ImuBinding>* bindings = nullptr);
/// Reads and parses a calibration file.
CalibrationLoadResult load_calibration(const std::string& path,
                                       const std::vector<fusion::ImuBinding>* bindings = nullptr);

/// Writes atomically (temporary file, fsync, rename). A message naming
/// the path and the failing step on error (the target is then untouched);
/// also refuses non-finite values and non-unit quaternions.
std::optional<std::string> save_calibration(const UserCalibration& c, const std::string& path);

/// The current UTC time as "YYYY-MM-DDTHH:MM:SSZ" (wall clock: metadata
/// only, never used by the pipeline).
std::string utc_timestamp_now();

}  // namespace demtrack
