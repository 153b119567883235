// Writes the seed corpora of hid_descriptor_fuzz, hid_sensor_fuzz and
// glove_5dt_fuzz with the codecs' own encoders. Not part of the build
// (only *_fuzz.cpp are); regenerate by hand:
//   g++-12 -std=gnu++20 -I. -I/usr/include/eigen3 tests/fuzz/hid_make_corpus.cpp \
//       build/dev/devices/libdemtrack_devices.a -o /tmp/hid_make_corpus
//   /tmp/hid_make_corpus tests/fuzz/corpus
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "devices/glove_5dt/glove_5dt.hpp"
#include "devices/hid/hid_descriptor_builder.hpp"
#include "devices/hid/hid_sensor.hpp"
#include "devices/hid/hid_sensor_hub.hpp"

namespace {

using namespace demtrack;
using Bytes = std::vector<std::uint8_t>;

void put(const std::filesystem::path& dir, const std::string& name, const Bytes& b) {
  std::filesystem::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary)
      .write(reinterpret_cast<const char*>(b.data()), static_cast<std::streamsize>(b.size()));
}

Bytes with_prefix(std::uint8_t first, const Bytes& b) {
  Bytes out{first};
  out.insert(out.end(), b.begin(), b.end());
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s CORPUS_ROOT\n", argv[0]);
    return 2;
  }
  const std::filesystem::path root = argv[1];
  const auto hub = hid::sensor_hub_descriptor();

  // Descriptors.
  const auto desc = root / "hid_descriptor_fuzz";
  put(desc, "sensor_hub", hub);
  put(desc, "sensor_hub_gyro_compass", hid::sensor_hub_descriptor({false, true, true, false}));
  hid::DescriptorBuilder kb;
  kb.usage_page(1).usage(6).collection(hid::CollectionType::application).report_id(1);
  kb.usage_page(7)
      .usage_min(0xE0)
      .usage_max(0xE7)
      .logical_min(0)
      .logical_max(1)
      .report_size(1)
      .report_count(8);
  kb.input(hid::flags::variable).report_count(1).report_size(8).input(hid::flags::constant);
  kb.report_count(6).logical_max(101).usage_min(0).usage_max(101).input(0);
  kb.push().report_id(2).usage_page(8).usage_min(1).usage_max(5).report_size(1).report_count(5);
  kb.output(hid::flags::variable).pop().end_collection();
  put(desc, "keyboard_ranges_push_pop", kb.bytes());
  hid::DescriptorBuilder dl;
  dl.usage_page(0x0C)
      .usage(1)
      .collection(hid::CollectionType::application)
      .delimiter(true)
      .usage(0xE9);
  dl.delimiter(false).delimiter(true).usage(0xEA).delimiter(false).logical_min(-1).logical_max(1);
  dl.report_size(2).report_count(1).unit(0xF012).unit_exponent(-2).input(hid::flags::variable |
                                                                         hid::flags::relative);
  dl.usage_extended(0x00200529)
      .logical_min(0)
      .logical_max(0xFFFFFFFF)
      .report_size(32)
      .feature(2)
      .end_collection();
  put(desc, "delimiters_units_extended", dl.bytes());

  // Sensor reports (mode byte 0: full hub, input).
  const auto sens = root / "hid_sensor_fuzz";
  const auto layout = hid::HidSensorLayout::from_descriptor(hub);
  ImuSample s;
  s.accel = Eigen::Vector3d(0.3, -9.7, 1.2);
  s.gyro = Eigen::Vector3d(0.01, 2.5, -1.0);
  s.mag = Eigen::Vector3d(20.0, -5.0, 42.0);
  s.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(1.0, Eigen::Vector3d::UnitZ()));
  s.device_ns = 123'456'789'000;
  int n = 0;
  for (const auto& r : layout.layout->encode(s))
    put(sens, "hub_input_" + std::to_string(n++), with_prefix(0x00, r));
  hid::CodecError e;
  put(sens, "hub_interval_feature",
      with_prefix(0x40,
                  *layout.layout->encode_report_interval(hid::kHubGyroReportId, 10'000'000, e)));
  put(sens, "hub_compass_null",
      with_prefix(0x00, *layout.layout->encode_input(hid::kHubCompassReportId, {}, e)));
  // Custom descriptor carried in the input: a one-accelerometer, unnumbered layout.
  hid::DescriptorBuilder one;
  one.usage_page(0x20)
      .usage(0x73)
      .collection(hid::CollectionType::physical)
      .usage_min(0x0453)
      .usage_max(0x0455);
  one.logical_min(-127)
      .logical_max(127)
      .report_size(8)
      .report_count(3)
      .unit_exponent(-1)
      .input(2)
      .end_collection();
  Bytes custom{0x80, static_cast<std::uint8_t>(one.bytes().size())};
  custom.insert(custom.end(), one.bytes().begin(), one.bytes().end());
  custom.insert(custom.end(), {0x10, 0xF0, 0x7F});
  put(sens, "custom_descriptor_accel", custom);

  // 5DT reports.
  const auto glove = root / "glove_5dt_fuzz";
  GloveSample g;
  for (std::size_t i = 0; i < 14; ++i)
    g.set(static_cast<GloveSensor>(i), 300.0 * static_cast<double>(i), 0.0);
  for (std::uint16_t pid : {0x00, 0x01, 0x06, 0x11, 0x16}) {
    const auto m = glove_5dt_model(pid);
    const auto r = encode_5dt_report(*m, g);
    put(glove, "pid_" + std::to_string(pid),
        with_prefix(static_cast<std::uint8_t>(pid), Bytes(r.begin(), r.end())));
  }
  Bytes neg(65, 0xFF);
  neg[0] = 0x80;  // permissive mode, all values -1
  put(glove, "loose_negative", neg);
  return 0;
}
