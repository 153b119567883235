// HID Sensor (usage page 0x20) IMU codec. The layout comes from the
// report descriptor alone: every input report that carries acceleration
// X/Y/Z, angular velocity X/Y/Z, magnetic flux X/Y/Z, the orientation
// quaternion or a timestamp becomes one SensorReport, and decodes to one
// ImuSample holding exactly the fields that report carries. Reports are
// not merged across report ids (a sensor hub sends accelerometer, gyro and
// compass reports at their own rates and times); the fuser combines them.
//
// Units: the descriptor's Unit and Unit Exponent convert counts to SI
// (m/s², rad/s, µT, unit quaternion, ns). With no Unit the Linux defaults
// apply (PROTOCOLS.md §4): acceleration in g, angular velocity in deg/s,
// magnetic flux in milligauss (0.1 µT), quaternion elements unscaled,
// timestamps in seconds, the report interval in ms; the exponent applies
// on top in every case.
//
// Sensor index: ImuSample::sensor is the occurrence number of the
// report's first quantity (the second accelerometer report of a hub is
// sensor 1), so a hub with one accelerometer, one gyro and one compass
// reports all three as sensor 0.
//
// Fields are found by usage, as the Linux sensor hub finds them: a field
// declared Array whose usage is a measurement is read as a variable one,
// and a negative logical maximum with a negative minimum (which would put
// every positive reading out of range) is widened to the element's largest
// value; each is a warning in HidSensorLayout::warnings().
//
// Quaternion element order is (x, y, z, w) by default (the HID Sensor
// Usages list the imaginary parts first); LayoutOptions can say (w, x, y,
// z). Orientation maps the sensor frame to an ENU earth frame (assumed:
// the usage tables do not name the earth frame).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "devices/decoder.hpp"
#include "devices/hid/hid_descriptor.hpp"
#include "fusion/samples.hpp"

namespace demtrack::hid {

/// One scalar element of a report and its conversion to SI.
struct SensorChannel {
  std::uint32_t bit_offset = 0;  ///< from the first data bit (after the id byte)
  std::uint32_t bits = 0;        ///< 1..64
  bool is_signed = false;        ///< logical minimum < 0
  bool null_state = false;       ///< out-of-range means "no value" instead of an error
  std::int64_t logical_min = 0;
  std::int64_t logical_max = 0;
  double scale = 1.0;  ///< SI units per count (m/s², rad/s, µT or 1)
};

/// Timestamp element: ns = raw * ns_multiplier, or raw / ns_divisor.
struct TimestampChannel {
  SensorChannel channel;
  std::int64_t ns_multiplier = 1;
  std::int64_t ns_divisor = 1;
};

/// The Report Interval property of a sensor (a feature report).
struct ReportIntervalProperty {
  std::uint8_t report_id = 0;   ///< feature report id (0 if unnumbered)
  std::size_t byte_length = 0;  ///< including the report-id byte feature reports always carry
  SensorChannel channel;        ///< scale: seconds per count
};

/// One input report the codec understands.
struct SensorReport {
  std::uint8_t report_id = 0;
  std::size_t byte_length = 0;  ///< as read from hidraw: with the id byte if numbered
  std::uint8_t sensor = 0;      ///< ImuSample::sensor for this report
  std::optional<std::array<SensorChannel, 3>> accel;  ///< m/s² per count
  std::optional<std::array<SensorChannel, 3>> gyro;   ///< rad/s per count
  std::optional<std::array<SensorChannel, 3>> mag;    ///< µT per count
  std::optional<std::array<SensorChannel, 4>> quat;   ///< (w, x, y, z) after reordering
  std::optional<TimestampChannel> timestamp;
  std::optional<ReportIntervalProperty> report_interval;
};

enum class QuaternionOrder : std::uint8_t { xyzw = 0, wxyz = 1 };

struct LayoutOptions {
  QuaternionOrder quaternion_order = QuaternionOrder::xyzw;
  ParseLimits limits{};
};

/// Something that went wrong, with its stable kind and a specific message.
struct CodecError {
  DecodeError kind = DecodeError::bad_descriptor;
  std::string message;
};

struct LayoutResult;

class HidSensorLayout {
 public:
  /// Parses the descriptor and maps its sensor fields. Fails with
  /// bad_descriptor (malformed or lying descriptor, or no sensor field at
  /// all) or unsupported (a unit the codec cannot convert, elements wider
  /// than 64 bits, an incomplete X/Y/Z triple).
  static LayoutResult from_descriptor(std::span<const std::uint8_t> descriptor,
                                      const LayoutOptions& options = {});
  static LayoutResult from_parsed(const ReportDescriptor& descriptor,
                                  const LayoutOptions& options = {});

  bool numbered() const { return numbered_; }
  /// What was read other than as declared, as Linux reads it (the
  /// descriptor's own warnings first): an Array field carrying a
  /// measurement usage, a negative logical maximum with a negative minimum.
  const std::vector<DescriptorWarning>& warnings() const { return warnings_; }
  const std::vector<SensorReport>& reports() const { return reports_; }
  const SensorReport* find(std::uint8_t report_id) const {
    const int i = index_[report_id];
    return i < 0 ? nullptr : &reports_[static_cast<std::size_t>(i)];
  }

  /// Decodes one input report (as hidraw delivers it) into `out`, filling
  /// sensor, device_ns and the measurement fields (not device_id/host_ns).
  /// Returns false with `error` set on bad input; `out` is then unspecified.
  /// A report whose every field holds its null value decodes to a sample
  /// without measurements (returns true; `has_data` tells).
  bool decode_input(std::span<const std::uint8_t> report, ImuSample& out, CodecError& error) const;

  /// Encodes `sample` into the input report `report_id`. Values are
  /// rounded to the nearest count and saturated to the logical range;
  /// quantities the sample lacks are written as the field's null value
  /// when it has one, else as the in-range value nearest 0.
  /// Fails (nullopt, `error` set) for an unknown id or non-finite values.
  std::optional<std::vector<std::uint8_t>> encode_input(std::uint8_t report_id,
                                                        const ImuSample& sample,
                                                        CodecError& error) const;
  /// Every input report of sensor `sample.sensor` that carries at least
  /// one quantity the sample has, in descriptor order.
  std::vector<std::vector<std::uint8_t>> encode(const ImuSample& sample) const;

  /// Feature report setting the report interval of the sensor that sends
  /// input report `input_report_id`. Fields other than the interval keep
  /// their bytes from `current` (a Get Feature result) when given, else 0.
  std::optional<std::vector<std::uint8_t>> encode_report_interval(
      std::uint8_t input_report_id, std::int64_t interval_ns, CodecError& error,
      std::span<const std::uint8_t> current = {}) const;
  /// Report interval (ns) from a feature report (byte 0 = report id).
  /// `input_report_id` tells which sensor's property to read.
  std::optional<std::int64_t> decode_report_interval(std::uint8_t input_report_id,
                                                     std::span<const std::uint8_t> feature,
                                                     CodecError& error) const;

 private:
  HidSensorLayout() { index_.fill(-1); }
  bool numbered_ = false;
  std::vector<SensorReport> reports_;
  std::vector<DescriptorWarning> warnings_;
  std::array<int, 256> index_{};
};

/// A layout, or why the descriptor could not give one.
struct LayoutResult {
  std::optional<HidSensorLayout> layout;
  CodecError error;  ///< meaningful when !layout
};

/// True when the sample carries any measurement (accel, gyro, mag, orientation).
bool has_data(const ImuSample& sample);

/// Decoder "hid-sensor": input reports → ImuSample; feature reports that
/// carry a report interval update report_interval_ns().
class HidSensorDecoder final : public Decoder {
 public:
  explicit HidSensorDecoder(HidSensorLayout layout) : layout_(std::move(layout)) {}
  void decode(const Packet& packet, SampleSink& sink) override;
  std::string_view name() const override { return "hid-sensor"; }
  const HidSensorLayout& layout() const { return layout_; }
  /// Last report interval seen in a feature report for the sensor sending
  /// input report `input_report_id`.
  std::optional<std::int64_t> report_interval_ns(std::uint8_t input_report_id) const {
    const SensorReport* r = layout_.find(input_report_id);
    if (r == nullptr) return std::nullopt;
    return intervals_[static_cast<std::size_t>(r - layout_.reports().data())];
  }

 private:
  HidSensorLayout layout_;
  std::vector<std::optional<std::int64_t>> intervals_ =
      std::vector<std::optional<std::int64_t>>(layout_.reports().size());
  ImuSample scratch_;
};

}  // namespace demtrack::hid
