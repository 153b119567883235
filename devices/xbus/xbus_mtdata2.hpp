// Xsens MTData2 (MID 0x36) payload codec: data ids, precisions, frames,
// fixed-point formats, and the mapping to and from ImuSample.
//
// Payload: repeated `DataID u16 BE | size u8 | data`, all values big-endian.
// DataID = type (mask 0xFFF0) | frame (mask 0x000C) | format (mask 0x0003).
// PROTOCOLS.md §2.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "devices/decoder.hpp"
#include "fusion/samples.hpp"

namespace demtrack::xbus {

/// Numeric format of floating-point data (DataID bits 0–1).
enum class Precision : std::uint8_t {
  float32 = 0,  ///< IEEE-754 binary32, 4 bytes per element
  fp1220 = 1,   ///< fixed point 12.20: int32 = round(x * 2^20), 4 bytes
  fp1632 = 2,   ///< fixed point 16.32: u32 fraction then int16 integer part, 6 bytes
  float64 = 3,  ///< IEEE-754 binary64, 8 bytes per element
};

/// Bytes per element of a precision (4 / 4 / 6 / 8).
constexpr std::size_t element_size(Precision p) {
  switch (p) {
    case Precision::float32:
    case Precision::fp1220: return 4;
    case Precision::fp1632: return 6;
    case Precision::float64: return 8;
  }
  return 4;
}

/// Data types (DataID with format and frame bits cleared).
enum class DataType : std::uint16_t {
  packet_counter = 0x1020,      ///< u16
  sample_time_fine = 0x1060,    ///< u32, 10 kHz ticks
  sample_time_coarse = 0x1070,  ///< u32, whole seconds
  quaternion = 0x2010,          ///< 4P, w x y z, sensor -> earth frame
  rotation_matrix = 0x2020,     ///< 9P, sensor -> earth, sent column by column
  euler = 0x2030,               ///< 3P, roll pitch yaw in degrees, R = Rz(yaw) Ry(pitch) Rx(roll)
  delta_v = 0x4010,             ///< 3P, m/s, sensor frame
  acceleration = 0x4020,        ///< 3P, m/s², sensor frame
  free_acceleration = 0x4030,   ///< 3P, m/s², earth frame
  rate_of_turn = 0x8020,        ///< 3P, rad/s, sensor frame
  delta_q = 0x8030,             ///< 4P, w x y z
  magnetic_field = 0xC020,      ///< 3P, a.u. (|earth field| ≈ 1), sensor frame
  status_byte = 0xE010,         ///< u8: bits 0..7 of the StatusWord (MT Manager offers either)
  status_word = 0xE020,         ///< u32, bits as PROTOCOLS.md §2
};

inline constexpr std::uint16_t kTypeMask = 0xFFF0;
inline constexpr std::uint16_t kFrameMask = 0x000C;
inline constexpr std::uint16_t kFormatMask = 0x0003;

/// Frame bits of a DataID (ENU 0x0, NED 0x4, NWU 0x8).
constexpr std::uint16_t frame_bits(EarthFrame f) {
  switch (f) {
    case EarthFrame::enu: return 0x0;
    case EarthFrame::ned: return 0x4;
    case EarthFrame::nwu: return 0x8;
  }
  return 0x0;
}

/// True for types whose data carries precision and frame bits.
bool is_floating(DataType t);
/// True for types expressed in the earth frame (frame bits matter).
bool is_earth_framed(DataType t);
/// Number of floating-point elements of a floating type (3, 4 or 9).
std::size_t element_count(DataType t);
/// Stable name ("quaternion", "rate_of_turn", ...), also used in profiles.
std::string_view to_string(DataType t);
std::optional<DataType> data_type_from_string(std::string_view name);
std::string_view to_string(Precision p);
std::optional<Precision> precision_from_string(std::string_view name);

/// One entry of the device's output configuration.
struct OutputItem {
  DataType type = DataType::packet_counter;
  Precision precision = Precision::float32;
  EarthFrame frame = EarthFrame::enu;
  /// Output rate in Hz; 0 and 0xFFFF mean "as fast as possible".
  std::uint16_t rate_hz = 0;

  /// The DataID sent on the wire (precision and frame bits only for
  /// floating types).
  std::uint16_t data_id() const;
  bool operator==(const OutputItem&) const = default;
};

/// The full output configuration (at most 32 items on an MTi).
struct OutputConfiguration {
  std::vector<OutputItem> items;
  bool operator==(const OutputConfiguration&) const = default;
};
inline constexpr std::size_t kMaxOutputItems = 32;

/// SetOutputConfiguration payload: (DataID u16 BE, frequency u16 BE) pairs.
std::vector<std::uint8_t> encode_output_configuration(const OutputConfiguration& config);
/// Parses an OutputConfiguration payload; nullopt (and `error` set) when
/// the length is not a multiple of 4, has more than 32 items, or names an
/// unknown type, format or frame.
std::optional<OutputConfiguration> decode_output_configuration(std::span<const std::uint8_t> data,
                                                               std::string& error);

/// fp12.20 <-> double. to_fp1220 returns nullopt outside [-2048, 2048).
double from_fp1220(std::int32_t raw);
std::optional<std::int32_t> to_fp1220(double x);
/// fp16.32 (48-bit two's complement number / 2^32) <-> double. The wire
/// order is the 32-bit fraction (BE) followed by the int16 integer part
/// (BE). to_fp1632 returns nullopt outside [-32768, 32768).
double from_fp1632(std::int64_t raw48);
std::optional<std::int64_t> to_fp1632(double x);

/// Sample-time conversions: SampleTimeFine counts 10 kHz ticks (100 µs).
inline constexpr std::int64_t kFineTickNs = 100'000;

/// Decodes an MTData2 payload into `out` (only the measurement fields;
/// device_id/host_ns are the caller's). Unknown data ids are skipped by
/// their size and counted as `unknown_id` without failing the message.
/// Returns false, with the error counted, for a truncated item, a size
/// that disagrees with the type and precision (`bad_length`), a NaN or
/// infinite float (`non_finite`), a non-unit quaternion or non-rotation
/// matrix (`out_of_range`), or conflicting/invalid frame bits
/// (`unsupported`). Orientation precedence when several are present:
/// quaternion, then rotation matrix, then Euler angles.
bool decode_mtdata2(std::span<const std::uint8_t> payload, ImuSample& out, DecodeErrors& errors);

/// Encodes the fields of `sample` named by `config`, in its order, into
/// an MTData2 payload appended to `out`. Items whose field the sample
/// lacks are left out (the device would not have them either). Returns an
/// empty string on success, else what went wrong (non-finite value, value
/// outside the fixed-point range); `out` is then unchanged.
std::string encode_mtdata2(const ImuSample& sample, const OutputConfiguration& config,
                           std::vector<std::uint8_t>& out);

/// Status word bits -> ImuStatus (raw kept as sent).
ImuStatus status_from_word(std::uint32_t word);

}  // namespace demtrack::xbus
