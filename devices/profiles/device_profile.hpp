// Device profiles: plain TOML files (devices/profiles/*.toml) that say how
// to recognise a device, which codec decodes it with which options, and
// where each of its channels goes on the body. Adding a device of a known
// protocol is adding a file. See devices/profiles/README.md for the schema.
//
// Validation is strict: unknown keys, wrong types, out-of-range values and
// inconsistent combinations are errors that name the file, line, column
// and key, and say what was expected.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "devices/dbc/mti_can_decoder.hpp"
#include "devices/toml/toml_error.hpp"
#include "devices/xbus/xbus_mtdata2.hpp"
#include "drivers/packet.hpp"
#include "fusion/samples.hpp"

namespace demtrack {

/// How to recognise the device: acceptor criteria as plain data (the
/// daemon maps them onto drivers/ acceptors). Unset fields match anything.
struct DeviceMatch {
  Transport transport = Transport::usb;
  std::optional<std::uint16_t> vid;
  std::vector<std::uint16_t> pids;  ///< any of these; empty = any
  std::optional<std::string> serial;
  std::optional<int> interface;  ///< USB interface number
  std::optional<std::uint16_t> usage_page;
  std::optional<std::uint16_t> usage;
  std::optional<std::string> manufacturer;   ///< substring of the manufacturer string
  std::optional<std::string> product;        ///< substring of the product string
  std::optional<std::string> can_interface;  ///< SocketCAN interface ("can0")
  std::optional<std::uint32_t> can_id;       ///< frames with (id & can_mask) == can_id
  std::uint32_t can_mask = 0;
  bool can_extended = false;  ///< match 29-bit ids
};

/// A signed permutation mapping sensor axes onto segment axes:
/// v_segment[i] = sign[i] * v_sensor[source[i]]. Written "x=-y, y=x, z=z".
struct AxisMap {
  std::array<std::uint8_t, 3> source{0, 1, 2};
  std::array<std::int8_t, 3> sign{1, 1, 1};

  /// R_segment_sensor: v_segment = matrix() * v_sensor. A rotation (det +1).
  Eigen::Matrix3d matrix() const;
  /// Parses "x=-y, y=x, z=z"; nullopt with `error` for syntax errors,
  /// repeated axes, or a reflection.
  static std::optional<AxisMap> parse(std::string_view text, std::string& error);
};

/// Which IMU sits on which body segment.
struct ImuChannel {
  std::uint8_t sensor = 0;  ///< ImuSample::sensor
  std::string segment;      ///< one of body_segments()
  AxisMap axes;
};

/// What a glove sensor measures at its joint.
enum class GloveMotion : std::uint8_t { flexion, abduction };

/// Which glove sensor drives which hand joint.
struct GloveChannel {
  GloveSensor sensor = GloveSensor::thumb_near;
  std::string joint;  ///< one of hand_joints() (OpenXR XR_EXT_hand_tracking names)
  GloveMotion motion = GloveMotion::flexion;
};

/// What a live daemon does to an Xbus device when it opens (`xbus.setup`).
enum class XbusSetup : std::uint8_t {
  /// GoToConfig, SetOutputConfiguration(`output`), GoToMeasurement before
  /// the device's data is used (daemon/station/xbus_device_setup.hpp).
  configure = 0,
  /// Leave the device as it is (configured with MT Manager): its stream is
  /// decoded from the first byte and nothing is written to it.
  none,
};
std::string_view to_string(XbusSetup s);

/// Options of the "xbus" codec.
struct XbusProfileOptions {
  xbus::OutputConfiguration output;  ///< sent with SetOutputConfiguration at start
  XbusSetup setup = XbusSetup::configure;
  /// USB OUT endpoint address the setup writes to (bit 7 clear); 0 = the
  /// first OUT endpoint of the claimed interface (the addresses are
  /// discovered from the descriptors, PROTOCOLS.md §2).
  std::uint8_t out_endpoint = 0;
};

/// Options of the "mti-can" codec.
struct MtiCanProfileOptions {
  std::string dbc;                   ///< path of the DBC, resolved against the profile's folder
  std::vector<MtiCanMessage> group;  ///< see MtiCanOptions::group
};

/// Options of the "5dt-ultra" codec.
struct Glove5dtProfileOptions {
  Hand hand = Hand::right;
  int sensors = 5;  ///< 5 or 14
};

struct DeviceProfile {
  std::string file;  ///< where it was loaded from
  std::string name;
  std::string description;
  std::string codec;  ///< "5dt-ultra", "hid-sensor", "xbus", "mti-can"
  DeviceMatch match;
  std::optional<XbusProfileOptions> xbus;
  std::optional<MtiCanProfileOptions> mti_can;
  std::optional<Glove5dtProfileOptions> glove_5dt;
  std::vector<ImuChannel> imus;
  std::vector<GloveChannel> gloves;
};

/// A profile problem: file, line, column, dotted key ("match.vid",
/// "imu[1].axes") and message; to_string() gives
/// "file:line:column: key 'match.vid': expected ...".
using ProfileError = TomlError;

struct ProfileLoadResult {
  std::optional<DeviceProfile> profile;  ///< set exactly when errors is empty
  std::vector<ProfileError> errors;
};

/// The codecs a profile may name.
const std::vector<std::string_view>& known_codecs();
/// Body segment names an IMU may sit on.
const std::vector<std::string_view>& body_segments();
/// Hand joint names a glove sensor may drive.
const std::vector<std::string_view>& hand_joints();

/// Parses profile text; `file` names it in errors and anchors relative paths.
ProfileLoadResult parse_profile(std::string_view text, const std::string& file);
/// Reads and parses a profile file.
ProfileLoadResult load_profile(const std::string& path);
/// Loads every *.toml in a folder, sorted by file name.
std::vector<ProfileLoadResult> load_profile_directory(const std::string& folder);

}  // namespace demtrack
