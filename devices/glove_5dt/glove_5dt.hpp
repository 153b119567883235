// 5DT Data Glove Ultra over USB HID (VID 0x5D70), PROTOCOLS.md §1.
//
// Model from the PID bits: bit 0 = left hand, bit 4 = 5-sensor glove,
// bits 1-2 = link (0b00 wired, 0b01 wireless port A, 0b11 wireless port
// B). VRPN tests the port-A bit before the port-B pattern and so reports
// port B as port A; here port B is tested first.
//
// Report: exactly 64 bytes, no report-id byte. Bytes 0-31 are 16 int16
// big-endian values; bytes 32-63 are unused. Each value is a fraction of
// 4096 (normalized = raw / 4096). 14-sensor gloves: raw[0..13] are the
// sensors thumb_near..little_far in the SDK order; 5-sensor gloves:
// raw[0, 3, 6, 9, 12] are thumb_near, index_near, middle_near, ring_near,
// little_near. The values are read as the 12-bit readings the 1/4096
// scale implies: a value outside 0..4095 is counted as out_of_range and
// the report dropped, unless the decoder is told to accept any int16.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string_view>

#include "devices/decoder.hpp"
#include "fusion/samples.hpp"

namespace demtrack {

inline constexpr std::uint16_t k5dtVendorId = 0x5D70;
inline constexpr std::size_t k5dtReportBytes = 64;
inline constexpr double k5dtScale = 1.0 / 4096.0;

enum class Glove5dtLink : std::uint8_t { wired = 0, wireless_a = 1, wireless_b = 2 };

struct Glove5dtModel {
  Hand hand = Hand::right;
  std::uint8_t sensors = 14;  ///< 5 or 14
  Glove5dtLink link = Glove5dtLink::wired;
  friend bool operator==(const Glove5dtModel&, const Glove5dtModel&) = default;
};

/// The model a PID names, or nullopt for a PID outside the table
/// (0x00-0x03, 0x06, 0x07, 0x10-0x13, 0x16, 0x17).
std::optional<Glove5dtModel> glove_5dt_model(std::uint16_t pid);
/// The PID of a model (inverse of glove_5dt_model).
std::uint16_t glove_5dt_pid(const Glove5dtModel& model);

/// Raw slots (0..15) that carry a sensor for this model, with its identity.
struct Glove5dtChannel {
  std::uint8_t slot;
  GloveSensor sensor;
};
std::span<const Glove5dtChannel> glove_5dt_channels(std::uint8_t sensors);

/// 64-byte report for `sample`: each present sensor the model carries is
/// written as round(raw) saturated to int16; everything else is zero.
std::array<std::uint8_t, k5dtReportBytes> encode_5dt_report(const Glove5dtModel& model,
                                                            const GloveSample& sample);

/// Decoder "5dt-ultra".
class Glove5dtDecoder final : public Decoder {
 public:
  explicit Glove5dtDecoder(Glove5dtModel model, bool accept_any_int16 = false)
      : model_(model), accept_any_int16_(accept_any_int16) {}
  void decode(const Packet& packet, SampleSink& sink) override;
  std::string_view name() const override { return "5dt-ultra"; }
  const Glove5dtModel& model() const { return model_; }

 private:
  Glove5dtModel model_;
  bool accept_any_int16_;
  GloveSample scratch_;
};

}  // namespace demtrack
