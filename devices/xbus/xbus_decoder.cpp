#include "devices/xbus/xbus_decoder.hpp"

#include <string>

namespace demtrack {

void XbusDecoder::decode(const Packet& packet, SampleSink& sink) {
  if (packet.kind == PacketKind::usb_out || packet.kind == PacketKind::usb_control) return;
  reassembler_.feed(packet.bytes);
  while (reassembler_.next(message_)) {
    ++messages_;
    switch (message_.mid) {
      case xbus::mid::kMtData2: {
        sample_.device_id = packet.device_id;
        sample_.host_ns = packet.t_ns;
        sample_.sensor = 0;
        if (xbus::decode_mtdata2(message_.data, sample_, errors_)) sink.on_imu(sample_);
        break;
      }
      case xbus::mid::kError: {
        if (message_.data.empty()) {
          errors_.count(DecodeError::device_error, "Xbus: error message (MID 0x42) without a code");
          break;
        }
        last_device_error_ = message_.data[0];
        errors_.count(DecodeError::device_error,
                      "Xbus: device reported error code " + std::to_string(message_.data[0]));
        break;
      }
      default: break;
    }
  }
}

}  // namespace demtrack
