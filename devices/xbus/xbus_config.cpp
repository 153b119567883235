#include "devices/xbus/xbus_config.hpp"

#include <algorithm>

#include "devices/hid_text.hpp"

namespace demtrack::xbus {

namespace {

std::string command_name(std::uint8_t mid) {
  switch (mid) {
    case mid::kGoToConfig: return "GoToConfig (0x30)";
    case mid::kSetOutputConfiguration: return "SetOutputConfiguration (0xc0)";
    case mid::kGoToMeasurement: return "GoToMeasurement (0x10)";
    default: return "MID " + hid::text::hex(mid);
  }
}

std::string error_name(std::uint8_t code) {
  switch (code) {
    case error_code::kInvalidPeriod: return "invalid period";
    case error_code::kInvalidMessage: return "invalid message";
    case error_code::kInvalidParameter: return "invalid parameter";
    default: return "unknown code";
  }
}

bool same_data_ids(const OutputConfiguration& a, const OutputConfiguration& b) {
  return std::equal(
      a.items.begin(), a.items.end(), b.items.begin(), b.items.end(),
      [](const OutputItem& x, const OutputItem& y) { return x.data_id() == y.data_id(); });
}

}  // namespace

std::string_view to_string(ConfigState s) {
  switch (s) {
    case ConfigState::idle: return "idle";
    case ConfigState::going_to_config: return "going_to_config";
    case ConfigState::setting_output: return "setting_output";
    case ConfigState::going_to_measurement: return "going_to_measurement";
    case ConfigState::measuring: return "measuring";
    case ConfigState::failed: return "failed";
  }
  return "unknown";
}

Configurator::Configurator(OutputConfiguration config, ConfiguratorOptions options)
    : requested_(std::move(config)), options_(options) {}

void Configurator::start(std::int64_t now_ns) {
  error_.clear();
  device_error_.reset();
  accepted_ = {};
  outgoing_.clear();
  send(mid::kGoToConfig, {}, ConfigState::going_to_config, now_ns);
}

void Configurator::send(std::uint8_t mid, std::vector<std::uint8_t> data, ConfigState next,
                        std::int64_t now) {
  pending_.bus_id = kMasterBusId;
  pending_.mid = mid;
  pending_.data = std::move(data);
  outgoing_.push_back(pending_);
  ++commands_sent_;
  attempts_ = 1;
  sent_ns_ = now;
  state_ = next;
}

void Configurator::fail(std::string why) {
  state_ = ConfigState::failed;
  error_ = std::move(why);
}

std::vector<Message> Configurator::take_outgoing() {
  std::vector<Message> out;
  out.swap(outgoing_);
  return out;
}

void Configurator::on_message(const Message& message, std::int64_t now_ns) {
  const bool waiting = state_ == ConfigState::going_to_config ||
                       state_ == ConfigState::setting_output ||
                       state_ == ConfigState::going_to_measurement;
  if (!waiting) return;
  if (message.mid == mid::kWakeUp) {
    // The device restarted (power glitch, watchdog, a Reset by another
    // tool). Answering keeps it in config mode, where the sequence resumes.
    outgoing_.push_back(Message{kMasterBusId, mid::kWakeUpAck, {}});
    ++wakeups_answered_;
    send(mid::kSetOutputConfiguration, encode_output_configuration(requested_),
         ConfigState::setting_output, now_ns);
    return;
  }
  if (message.mid == mid::kError) {
    if (message.data.empty()) {
      fail("device error without a code in reply to " + command_name(pending_.mid));
      return;
    }
    device_error_ = message.data[0];
    fail("device error " + hid::text::hex(message.data[0]) + " (" + error_name(message.data[0]) +
         ") in reply to " + command_name(pending_.mid));
    return;
  }
  // Anything but the awaited acknowledgement (MTData2 still streaming
  // before GoToConfig takes effect, stray replies) is not for us.
  if (message.mid != static_cast<std::uint8_t>(pending_.mid + 1)) return;
  switch (state_) {
    case ConfigState::going_to_config:
      send(mid::kSetOutputConfiguration, encode_output_configuration(requested_),
           ConfigState::setting_output, now_ns);
      break;
    case ConfigState::setting_output: {
      std::string why;
      auto echo = decode_output_configuration(message.data, why);
      if (!echo) {
        fail("device's OutputConfiguration reply is malformed: " + why);
        return;
      }
      if (!same_data_ids(*echo, requested_)) {
        fail("device accepted a different output configuration (" +
             std::to_string(echo->items.size()) + " items) than requested (" +
             std::to_string(requested_.items.size()) + " items)");
        return;
      }
      // Rates may come back adjusted (0 = maximum resolved by the device).
      accepted_ = std::move(*echo);
      send(mid::kGoToMeasurement, {}, ConfigState::going_to_measurement, now_ns);
      break;
    }
    case ConfigState::going_to_measurement: state_ = ConfigState::measuring; break;
    default: break;
  }
}

void Configurator::poll(std::int64_t now_ns) {
  const bool waiting = state_ == ConfigState::going_to_config ||
                       state_ == ConfigState::setting_output ||
                       state_ == ConfigState::going_to_measurement;
  if (!waiting || now_ns - sent_ns_ < options_.reply_timeout_ns) return;
  if (attempts_ > options_.retries) {
    fail("no reply to " + command_name(pending_.mid) + " within " +
         std::to_string(options_.reply_timeout_ns / 1'000'000) + " ms after " +
         std::to_string(attempts_) + " attempts");
    return;
  }
  outgoing_.push_back(pending_);
  ++commands_sent_;
  ++attempts_;
  sent_ns_ = now_ns;
}

DeviceResponder::DeviceResponder(OutputConfiguration stored, bool measuring)
    : config_(std::move(stored)), measuring_(measuring) {}

void DeviceResponder::on_host_message(const Message& message, std::vector<Message>& replies) {
  const auto reply = [&](std::uint8_t mid, std::vector<std::uint8_t> data = {}) {
    replies.push_back(Message{kMasterBusId, mid, std::move(data)});
  };
  if (ignore_mid_ && *ignore_mid_ == message.mid && ignore_count_ > 0) {
    if (--ignore_count_ == 0) ignore_mid_.reset();
    return;
  }
  if (fail_mid_ && *fail_mid_ == message.mid) {
    fail_mid_.reset();
    reply(mid::kError, {fail_code_});
    return;
  }
  if (awaiting_wakeup_ack_) {
    if (message.mid == mid::kWakeUpAck) {
      awaiting_wakeup_ack_ = false;
      measuring_ = false;  // config mode; the protocol sends no reply
      return;
    }
    wakeup_window_elapsed();  // anything else: the device did not stay in config
  }
  switch (message.mid) {
    case mid::kReset:
      reply(mid::kResetAck);
      replies.push_back(power_up());
      break;
    case mid::kGoToConfig:
      measuring_ = false;
      reply(mid::kGoToConfigAck);
      break;
    case mid::kGoToMeasurement:
      if (measuring_) {
        reply(mid::kError, {error_code::kInvalidMessage});
        break;
      }
      measuring_ = true;
      reply(mid::kGoToMeasurementAck);
      break;
    case mid::kReqDeviceId: reply(mid::kDeviceId, {0x06, 0x80, 0x00, 0x01}); break;
    case mid::kSetOutputConfiguration: {
      if (measuring_) {
        reply(mid::kError, {error_code::kInvalidMessage});
        break;
      }
      if (message.data.empty()) {  // a request: report the current configuration
        reply(mid::kOutputConfiguration, encode_output_configuration(config_));
        break;
      }
      std::string why;
      auto config = decode_output_configuration(message.data, why);
      if (!config) {
        reply(mid::kError, {error_code::kInvalidParameter});
        break;
      }
      config_ = std::move(*config);
      reply(mid::kOutputConfiguration, encode_output_configuration(config_));
      break;
    }
    default: reply(mid::kError, {error_code::kInvalidMessage}); break;
  }
}

Message DeviceResponder::power_up() {
  measuring_ = false;
  awaiting_wakeup_ack_ = true;
  return Message{kMasterBusId, mid::kWakeUp, {}};
}

void DeviceResponder::wakeup_window_elapsed() {
  if (!awaiting_wakeup_ack_) return;
  awaiting_wakeup_ack_ = false;
  measuring_ = true;  // with the stored configuration
}

std::optional<Message> DeviceResponder::measurement(const ImuSample& sample,
                                                    std::string& error) const {
  if (!measuring_) {
    error = "device is in config mode";
    return std::nullopt;
  }
  Message m{kMasterBusId, mid::kMtData2, {}};
  error = encode_mtdata2(sample, config_, m.data);
  if (!error.empty()) return std::nullopt;
  return m;
}

}  // namespace demtrack::xbus
