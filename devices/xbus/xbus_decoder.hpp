// The "xbus" codec: Xsens MTi over USB bulk. Reassembles Xbus messages
// from IN transfers and turns MTData2 messages into ImuSamples.
#pragma once

#include <cstdint>
#include <optional>
#include <string_view>

#include "devices/decoder.hpp"
#include "devices/xbus/xbus_frame.hpp"
#include "devices/xbus/xbus_mtdata2.hpp"

namespace demtrack {

/// Decoder for the Xsens Xbus protocol (name "xbus").
///
/// Accepts `usb_in` packets (host-bound bulk data); OUT and control
/// packets in a recording are the host's own commands and are skipped
/// without error. A message split across transfers gets the host time of
/// the transfer that completed it. Error messages (MID 0x42) count as
/// `device_error` with their code; acknowledgements and other replies are
/// left to the configuration sequence (XbusConfigurator) and ignored here.
class XbusDecoder final : public Decoder {
 public:
  XbusDecoder() : reassembler_(errors_) {}

  void decode(const Packet& packet, SampleSink& sink) override;
  std::string_view name() const override { return "xbus"; }

  /// The error code of the last MID 0x42 message, if any arrived.
  std::optional<std::uint8_t> last_device_error() const { return last_device_error_; }
  /// Valid messages seen (any MID).
  std::uint64_t messages() const { return messages_; }
  /// Forgets partial messages (call after a reconnect).
  void reset() { reassembler_.reset(); }

 private:
  xbus::StreamReassembler reassembler_;
  xbus::Message message_;
  ImuSample sample_;
  std::optional<std::uint8_t> last_device_error_;
  std::uint64_t messages_ = 0;
};

}  // namespace demtrack
