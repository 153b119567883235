// make_decoder (devices/pipeline/pipeline.hpp): the codec a profile names, built
// from the profile's options.
#include <memory>
#include <string>

#include "devices/dbc/dbc_parser.hpp"
#include "devices/dbc/mti_can_decoder.hpp"
#include "devices/glove_5dt/glove_5dt.hpp"
#include "devices/hid/hid_sensor.hpp"
#include "devices/pipeline/pipeline.hpp"
#include "devices/xbus/xbus_decoder.hpp"

namespace demtrack {

namespace {

std::unique_ptr<Decoder> make_5dt(const PipelineDevice& d, const std::string& at,
                                  std::string& error) {
  if (!d.profile.glove_5dt) {
    error = at + "codec 5dt-ultra needs the profile's [glove_5dt] options (hand, sensors)";
    return nullptr;
  }
  const Glove5dtProfileOptions& o = *d.profile.glove_5dt;
  if (o.sensors != 5 && o.sensors != 14) {
    error = at + "5dt-ultra sensors = " + std::to_string(o.sensors) + ", expected 5 or 14";
    return nullptr;
  }
  Glove5dtModel model;
  model.hand = o.hand;
  model.sensors = static_cast<std::uint8_t>(o.sensors);
  return std::make_unique<Glove5dtDecoder>(model);
}

std::unique_ptr<Decoder> make_hid_sensor(const PipelineDevice& d, const std::string& at,
                                         std::string& error) {
  if (d.report_descriptor.empty()) {
    error = at + "codec hid-sensor needs the device's HID report descriptor, none given";
    return nullptr;
  }
  hid::LayoutResult r = hid::HidSensorLayout::from_descriptor(d.report_descriptor);
  if (!r.layout) {
    error = at + "HID report descriptor (" + std::to_string(d.report_descriptor.size()) +
            " bytes) unusable: " + std::string(to_string(r.error.kind)) + ": " + r.error.message;
    return nullptr;
  }
  return std::make_unique<hid::HidSensorDecoder>(std::move(*r.layout));
}

std::unique_ptr<Decoder> make_mti_can(const PipelineDevice& d, const std::string& at,
                                      std::string& error) {
  if (!d.profile.mti_can || d.profile.mti_can->dbc.empty()) {
    error = at + "codec mti-can needs the profile's [mti_can] dbc file";
    return nullptr;
  }
  const MtiCanProfileOptions& o = *d.profile.mti_can;
  // The profile loader already resolved the path against the profile's folder.
  dbc::ParseResult parsed = dbc::parse_file(o.dbc);
  if (!parsed.database) {
    error = at + "DBC " + (parsed.error ? parsed.error->to_string() : o.dbc + ": unreadable");
    return nullptr;
  }
  std::string why;
  auto layout =
      MtiCanLayout::bind(std::make_shared<const dbc::Database>(std::move(*parsed.database)), why);
  if (!layout) {
    error = at + "DBC " + o.dbc + " does not fit the MTi CAN messages: " + why;
    return nullptr;
  }
  MtiCanOptions options;
  options.group = o.group;
  // One MTi per CAN device: its samples carry the sensor index the profile
  // binds, so a profile may number its only IMU other than 0.
  options.sensor = d.profile.imus.empty() ? 0 : d.profile.imus.front().sensor;
  return std::make_unique<MtiCanDecoder>(std::move(*layout), options);
}

}  // namespace

std::unique_ptr<Decoder> make_decoder(const PipelineDevice& device, std::string& error) {
  const std::string at = "slot '" + device.slot + "': ";
  const std::string& codec = device.profile.codec;
  if (codec == "5dt-ultra") return make_5dt(device, at, error);
  if (codec == "hid-sensor") return make_hid_sensor(device, at, error);
  // Xbus data is self-describing (MTData2 data ids); the profile's output
  // configuration is what the host sends the device, not decoder state.
  if (codec == "xbus") return std::make_unique<XbusDecoder>();
  if (codec == "mti-can") return make_mti_can(device, at, error);
  std::string known;
  for (const std::string_view c : known_codecs())
    known += (known.empty() ? "" : ", ") + std::string(c);
  error = at + "unknown codec '" + codec + "' (known: " + known + ")";
  return nullptr;
}

}  // namespace demtrack
