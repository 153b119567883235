// Fuzzes the HID report descriptor parser and the HID Sensor layout built
// on it. Invariants checked beyond "no crash, no sanitizer report": every
// field lies inside its report, a failed parse names an offset inside the
// input, every warning (a tolerated item: a usage range cut at the limit,
// an Array measurement, a negative logical maximum) names an offset inside
// the input, and every field element can be extracted from a report of the
// declared length.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <span>
#include <vector>

#include "devices/hid/hid_bits.hpp"
#include "devices/hid/hid_descriptor.hpp"
#include "devices/hid/hid_sensor.hpp"

namespace {
void check(bool ok) {
  if (!ok) std::abort();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace demtrack::hid;
  const std::span<const std::uint8_t> bytes(data, size);
  const ParseResult r = parse_report_descriptor(bytes);
  if (!r.ok()) {
    check(!r.error.empty());
    check(r.error_offset < size || size == 0);
    return 0;
  }
  const ReportDescriptor& d = *r.descriptor;
  for (const DescriptorWarning& w : d.warnings) check(w.offset < size && !w.message.empty());
  std::vector<std::uint8_t> report;
  for (const Report& rep : d.reports) {
    check(rep.id != 0 || !d.numbered);
    report.assign(d.byte_length(rep, false), 0xA5);
    for (std::size_t fi : rep.fields) {
      const Field& f = d.fields[fi];
      check(f.report_id == rep.id && f.type == rep.type);
      check(std::uint64_t{f.bit_offset} + std::uint64_t{f.size} * f.count <= rep.bit_length);
      if (f.size > 64) continue;
      for (std::uint32_t i = 0; i < f.count && i < 64; ++i) {
        std::uint64_t v = 0;
        check(extract_bits(report, f.element_bit_offset(i), f.size, v));
      }
    }
  }
  const LayoutResult layout = HidSensorLayout::from_parsed(d);
  if (layout.layout) {
    for (const DescriptorWarning& w : layout.layout->warnings())
      check(w.offset < size && !w.message.empty());
    for (const SensorReport& sr : layout.layout->reports())
      check(layout.layout->find(sr.report_id) == &sr);
  } else {
    check(!layout.error.message.empty());
  }
  return 0;
}
