#include "daemon/station/xbus_device_setup.hpp"

#include <algorithm>
#include <utility>

#include "devices/hid_text.hpp"

namespace demtrack::daemon {

bool needs_xbus_setup(const DeviceProfile& profile) {
  return profile.codec == "xbus" && profile.match.transport == Transport::usb && profile.xbus &&
         profile.xbus->setup == XbusSetup::configure;
}

std::string_view to_string(XbusDeviceSetup::State s) {
  switch (s) {
    case XbusDeviceSetup::State::idle: return "idle";
    case XbusDeviceSetup::State::running: return "running";
    case XbusDeviceSetup::State::measuring: return "measuring";
    case XbusDeviceSetup::State::failed: return "failed";
  }
  return "unknown";
}

XbusDeviceSetup::XbusDeviceSetup(xbus::OutputConfiguration wanted, std::uint8_t out_endpoint,
                                 XbusSetupOptions options, Writer writer)
    : wanted_(std::move(wanted)),
      out_endpoint_(out_endpoint),
      options_(options),
      writer_(std::move(writer)) {}

const xbus::OutputConfiguration& XbusDeviceSetup::accepted_configuration() const {
  static const xbus::OutputConfiguration kNone;
  return configurator_ ? configurator_->accepted_configuration() : kNone;
}

XbusDeviceSetup::Outcome XbusDeviceSetup::begin(std::int64_t now_ns) {
  consecutive_failures_ = 0;
  last_failure_.clear();
  return restart(now_ns);
}

XbusDeviceSetup::Outcome XbusDeviceSetup::restart(std::int64_t now_ns) {
  ++counters_.sequences;
  reassembler_.reset();
  configurator_.emplace(wanted_, options_.configurator);
  configurator_->start(now_ns);
  state_ = State::running;
  return flush(now_ns);
}

void XbusDeviceSetup::cancel() {
  state_ = State::idle;
  configurator_.reset();
  reassembler_.reset();
}

XbusDeviceSetup::Outcome XbusDeviceSetup::on_packet(const Packet& packet, std::int64_t now_ns) {
  if (state_ != State::running) {
    if (state_ != State::measuring) ++counters_.dropped_packets;
    return {};
  }
  ++counters_.dropped_packets;
  if (packet.kind != PacketKind::usb_in) return {};  // only the device's own bytes answer
  reassembler_.feed(packet.bytes);
  while (reassembler_.next(message_)) {
    if (message_.mid == xbus::mid::kMtData2) {
      // Still measuring in the old configuration (or not yet switched).
      ++counters_.ignored_mtdata2;
      continue;
    }
    configurator_->on_message(message_, now_ns);
    if (configurator_->failed()) return fail(configurator_->error(), now_ns);
    if (configurator_->done()) {
      // The rest of this packet is measurement data: the caller passes the
      // whole packet on, so it is not counted as dropped.
      --counters_.dropped_packets;
      state_ = State::measuring;
      consecutive_failures_ = 0;
      last_failure_.clear();
      Outcome o;
      o.kind = Outcome::Kind::measuring;
      o.message = "xbus setup: measuring, " +
                  std::to_string(configurator_->accepted_configuration().items.size()) +
                  " outputs configured";
      o.report = true;
      return o;
    }
    Outcome o = flush(now_ns);
    if (o.kind != Outcome::Kind::none) return o;
  }
  return {};
}

XbusDeviceSetup::Outcome XbusDeviceSetup::poll(std::int64_t now_ns) {
  if (state_ == State::failed) {
    if (now_ns < retry_at_ns_) return {};
    return restart(now_ns);
  }
  if (state_ != State::running) return {};
  configurator_->poll(now_ns);
  if (configurator_->failed()) return fail(configurator_->error(), now_ns);
  return flush(now_ns);
}

XbusDeviceSetup::Outcome XbusDeviceSetup::flush(std::int64_t now_ns) {
  for (const xbus::Message& m : configurator_->take_outgoing()) {
    drivers::OutMessage out;
    out.request = drivers::Request::usb_out;
    out.endpoint = out_endpoint_;
    out.timeout = options_.write_timeout;
    xbus::encode(m, out.data);
    const drivers::WriteResult r = writer_(out);
    if (!r.ok()) {
      return fail("writing Xbus message " + hid::text::hex(m.mid) + " failed: " + r.error->message,
                  now_ns);
    }
    ++counters_.commands_written;
  }
  return {};
}

std::int64_t XbusDeviceSetup::next_backoff_ns() {
  std::int64_t b = options_.retry_initial.count();
  for (int i = 1; i < consecutive_failures_ && b < options_.retry_max.count(); ++i) b *= 2;
  return std::min(b, options_.retry_max.count());
}

XbusDeviceSetup::Outcome XbusDeviceSetup::fail(std::string why, std::int64_t now_ns) {
  ++counters_.failures;
  ++consecutive_failures_;
  state_ = State::failed;
  retry_at_ns_ = now_ns + next_backoff_ns();
  Outcome o;
  o.kind = Outcome::Kind::failed;
  o.message = "xbus setup: " + why;
  o.report = o.message != last_failure_;
  last_failure_ = o.message;
  return o;
}

}  // namespace demtrack::daemon
