// The "mti-can" codec: Xsens MTi-600 family (MTi-680) CAN output, decoded
// through a DBC (devices/dbc/xsens_mti680.dbc or one with the same message
// and signal names, e.g. with other CAN ids) into ImuSamples, and encoded
// back into frames for simulated devices.
//
// Grouping: the MTi sends one frame per output (SampleTime, Quaternion,
// RateOfTurn, ...) per output period. Frames are grouped into one sample:
//  - a SampleTime frame starts a new group, unless it repeats the pending
//    group's time (then it belongs to it); the MTi (and our encoder) sends
//    SampleTime first in each period;
//  - a data frame whose kind the pending group already holds also starts
//    a new group (a period without SampleTime output);
//  - with MtiCanOptions::group set, a group is emitted as soon as it holds
//    every listed message, without waiting for the next period (no added
//    latency); otherwise it is emitted when the next group starts, or by
//    flush().
// host_ns of a sample is the receive time of its group's first frame.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "devices/dbc/dbc_codec.hpp"
#include "devices/dbc/dbc_database.hpp"
#include "devices/decoder.hpp"

namespace demtrack {

/// The MTi CAN messages demtrack maps onto ImuSample.
enum class MtiCanMessage : std::uint8_t {
  error,              ///< "Error": ErrorCode
  warning,            ///< "Warning": WarningCode
  sample_time,        ///< "SampleTime": SampleTimeUs (µs)
  group_counter,      ///< "GroupCounter": GroupCounter
  status_word,        ///< "StatusWord": StatusWord (Xbus bits)
  quaternion,         ///< "Quaternion": QuatW/X/Y/Z, sensor -> earth frame
  delta_q,            ///< "DeltaQ": DeltaQW/X/Y/Z
  rate_of_turn,       ///< "RateOfTurn": GyrX/Y/Z, rad/s
  delta_v,            ///< "DeltaV": DeltaVX/Y/Z mantissas, DeltaVExponent; v = raw·2^-e m/s
  acceleration,       ///< "Acceleration": AccX/Y/Z, m/s²
  free_acceleration,  ///< "FreeAcceleration": FreeAccX/Y/Z, m/s²
  magnetic_field,     ///< "MagneticField": MagX/Y/Z, a.u.
};
inline constexpr std::size_t kMtiCanMessageCount = 12;

/// DBC message name of a kind ("SampleTime", ...).
std::string_view dbc_name(MtiCanMessage m);
std::optional<MtiCanMessage> mti_can_message_from_name(std::string_view dbc_message_name);

struct MtiCanOptions {
  /// Messages that make a complete group (see the grouping rules above).
  std::vector<MtiCanMessage> group;
  /// Sensor index written into samples.
  std::uint8_t sensor = 0;
};

/// Binds the DBC's messages and signals to MtiCanMessage kinds. Shared by
/// decoder and encoder.
class MtiCanLayout {
 public:
  /// Checks that every MtiCanMessage the DBC defines has the expected
  /// signals; messages it lacks are simply not decoded. nullopt with
  /// `error` set when a message has the wrong signals.
  static std::optional<MtiCanLayout> bind(std::shared_ptr<const dbc::Database> db,
                                          std::string& error);

  const dbc::Database& database() const { return *db_; }
  const dbc::Codec& codec() const { return *codec_; }
  /// The DBC message for a kind, or nullptr.
  const dbc::Message* message(MtiCanMessage m) const {
    return messages_[static_cast<std::size_t>(m)];
  }
  /// Kind of a DBC message, or nullopt for messages demtrack does not map.
  std::optional<MtiCanMessage> kind(const dbc::Message* m) const;

 private:
  std::shared_ptr<const dbc::Database> db_;
  std::shared_ptr<const dbc::Codec> codec_;
  std::array<const dbc::Message*, kMtiCanMessageCount> messages_{};
};

class MtiCanDecoder final : public Decoder {
 public:
  MtiCanDecoder(MtiCanLayout layout, MtiCanOptions options = {});

  /// Decodes one CAN frame (kind can or can_fd). Frames of DBC messages
  /// demtrack does not map (Euler, Temperature, ...) are skipped and
  /// counted in ignored().
  void decode(const Packet& packet, SampleSink& sink) override;
  std::string_view name() const override { return "mti-can"; }
  /// Emits the pending group, if any (end of a recording, device stop).
  void flush(SampleSink& sink);

  std::uint64_t ignored() const { return ignored_; }
  std::uint64_t warnings() const { return warnings_; }
  std::optional<std::uint8_t> last_device_error() const { return last_device_error_; }

 private:
  void begin_group(const Packet& p);
  void emit(SampleSink& sink);

  MtiCanLayout layout_;
  MtiCanOptions options_;
  std::vector<dbc::SignalValue> values_;
  ImuSample pending_;
  bool has_pending_ = false;
  std::uint32_t present_ = 0;  // bit per MtiCanMessage in the pending group
  std::uint32_t complete_mask_ = 0;
  std::uint64_t ignored_ = 0;
  std::uint64_t warnings_ = 0;
  std::optional<std::uint8_t> last_device_error_;
};

/// Encodes an ImuSample into the MTi's CAN frames: SampleTime first, then
/// GroupCounter, StatusWord, Quaternion, DeltaQ, RateOfTurn, DeltaV,
/// Acceleration, FreeAcceleration, MagneticField — those in `outputs`
/// that the sample has (and the DBC defines).
class MtiCanEncoder {
 public:
  explicit MtiCanEncoder(MtiCanLayout layout, std::vector<MtiCanMessage> outputs = {});

  /// Appends one Packet per frame to `out` (transport can, kind can,
  /// t_ns = sample.host_ns, device_id = sample.device_id). Empty string
  /// on success, else why (value outside the 16-bit range, ...); `out` is
  /// then unchanged.
  std::string encode(const ImuSample& sample, std::vector<Packet>& out) const;

 private:
  MtiCanLayout layout_;
  std::vector<MtiCanMessage> outputs_;
};

}  // namespace demtrack
