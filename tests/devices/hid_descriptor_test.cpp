#include "devices/hid/hid_descriptor.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <vector>

#include "devices/hid/hid_descriptor_builder.hpp"
#include "devices/hid/hid_sensor_hub.hpp"
#include "devices/hid/hid_sensor_usages.hpp"

namespace demtrack::hid {
namespace {

using Bytes = std::vector<std::uint8_t>;

ReportDescriptor parse_ok(const Bytes& b) {
  ParseResult r = parse_report_descriptor(b);
  EXPECT_TRUE(r.ok()) << r.error;
  return r.ok() ? *r.descriptor : ReportDescriptor{};
}

ParseResult parse_bad(const Bytes& b) {
  ParseResult r = parse_report_descriptor(b);
  EXPECT_FALSE(r.ok());
  return r;
}

// Hand-assembled two-sensor hub (bytes written from HID 1.11 §6.2.2 and
// the HID Sensor Usages, not by the builder).
const Bytes kHub = {
    0x05, 0x20,                    // 0  Usage Page (Sensor)
    0x09, 0x01,                    // 2  Usage (Sensor)
    0xA1, 0x01,                    // 4  Collection (Application)
    0x85, 0x01,                    // 6    Report ID 1
    0x09, 0x73,                    // 8    Usage (Accelerometer 3D)
    0xA1, 0x00,                    // 10   Collection (Physical)
    0x0A, 0x0E, 0x03,              // 12     Usage (Report Interval)
    0x15, 0x00,                    // 15     Logical Minimum 0
    0x27, 0xFF, 0xFF, 0xFF, 0xFF,  // 17     Logical Maximum 0xFFFFFFFF (unsigned: min >= 0)
    0x75, 0x20,                    // 22     Report Size 32
    0x95, 0x01,                    // 24     Report Count 1
    0x55, 0x00,                    // 26     Unit Exponent 0
    0xB1, 0x02,                    // 28     Feature (Data,Var,Abs)
    0x0A, 0x53, 0x04,              // 30     Usage (Acceleration X)
    0x0A, 0x54, 0x04,              // 33     Usage (Acceleration Y)
    0x0A, 0x55, 0x04,              // 36     Usage (Acceleration Z)
    0x16, 0x01, 0x80,              // 39     Logical Minimum -32767
    0x26, 0xFF, 0x7F,              // 42     Logical Maximum 32767
    0x75, 0x10,                    // 45     Report Size 16
    0x95, 0x03,                    // 47     Report Count 3
    0x66, 0x11, 0xE0,              // 49     Unit (m/s²)
    0x55, 0x0E,                    // 52     Unit Exponent -2
    0x81, 0x02,                    // 54     Input (Data,Var,Abs)
    0xC0,                          // 56   End Collection
    0x85, 0x02,                    // 57   Report ID 2
    0x09, 0x76,                    // 59   Usage (Gyrometer 3D)
    0xA1, 0x00,                    // 61   Collection (Physical)
    0x0A, 0x57, 0x04,              // 63     Usage (Angular Velocity X)
    0x0A, 0x58, 0x04,              // 66
    0x0A, 0x59, 0x04,              // 69
    0x16, 0x00, 0x80,              // 72     Logical Minimum -32768
    0x26, 0xFF, 0x7F,              // 75     Logical Maximum 32767
    0x65, 0x00,                    // 78     Unit (none)
    0x55, 0x0F,                    // 80     Unit Exponent -1
    0x81, 0x02,                    // 82     Input (Data,Var,Abs)
    0x0A, 0x29, 0x05,              // 84     Usage (Timestamp)
    0x15, 0x00,                    // 87     Logical Minimum 0
    0x27, 0xFF, 0xFF, 0xFF, 0x7F,  // 89     Logical Maximum 0x7FFFFFFF
    0x75, 0x20,                    // 94     Report Size 32
    0x95, 0x01,                    // 96     Report Count 1
    0x66, 0x01, 0x10,              // 98     Unit (s)
    0x55, 0x0A,                    // 101    Unit Exponent -6
    0x81, 0x02,                    // 103    Input (Data,Var,Abs)
    0xC0,                          // 105  End Collection
    0xC0,                          // 106 End Collection
};

TEST(HidDescriptor, GoldenSensorHubParsesToExpectedFields) {
  const ReportDescriptor d = parse_ok(kHub);
  EXPECT_TRUE(d.numbered);
  ASSERT_EQ(d.collections.size(), 3U);
  EXPECT_EQ(d.collections[0].type, 0x01);
  EXPECT_EQ(d.collections[0].usage, sensor::kSensorCollection);
  EXPECT_EQ(d.collections[0].parent, -1);
  EXPECT_EQ(d.collections[1].usage, sensor::kAccelerometer3D);
  EXPECT_EQ(d.collections[1].parent, 0);
  EXPECT_EQ(d.collections[1].offset, 10U);
  EXPECT_EQ(d.collections[2].usage, sensor::kGyrometer3D);
  EXPECT_EQ(d.collections[2].type, 0x00);

  ASSERT_EQ(d.fields.size(), 4U);
  ASSERT_EQ(d.reports.size(), 3U);

  const Report* feat = d.find(ReportType::feature, 1);
  ASSERT_NE(feat, nullptr);
  EXPECT_EQ(feat->bit_length, 32U);
  EXPECT_EQ(d.byte_length(*feat, true), 5U);
  const Field& interval = d.fields[feat->fields.at(0)];
  EXPECT_EQ(interval.element_usage(0), sensor::kReportInterval);
  EXPECT_EQ(interval.logical_min, 0);
  EXPECT_EQ(interval.logical_max, 0xFFFFFFFFLL);
  EXPECT_EQ(interval.offset, 28U);

  const Report* acc = d.find(ReportType::input, 1);
  ASSERT_NE(acc, nullptr);
  EXPECT_EQ(acc->bit_length, 48U);
  EXPECT_EQ(d.byte_length(*acc, true), 7U);
  const Field& a = d.fields[acc->fields.at(0)];
  EXPECT_EQ(a.bit_offset, 0U);
  EXPECT_EQ(a.size, 16U);
  EXPECT_EQ(a.count, 3U);
  EXPECT_EQ(a.usages, (std::vector<std::uint32_t>{0x200453, 0x200454, 0x200455}));
  EXPECT_EQ(a.logical_min, -32767);
  EXPECT_EQ(a.logical_max, 32767);
  EXPECT_EQ(a.unit, 0xE011U);
  EXPECT_EQ(a.unit_exponent, -2);
  EXPECT_TRUE(a.is_variable());
  EXPECT_FALSE(a.is_constant());
  EXPECT_TRUE(a.is_signed());
  EXPECT_EQ(a.collection_path, (std::vector<int>{0, 1}));
  EXPECT_TRUE(d.within(a, sensor::kAccelerometer3D));
  EXPECT_FALSE(d.within(a, sensor::kGyrometer3D));

  const Report* gyr = d.find(ReportType::input, 2);
  ASSERT_NE(gyr, nullptr);
  EXPECT_EQ(gyr->bit_length, 80U);
  ASSERT_EQ(gyr->fields.size(), 2U);
  const Field& g = d.fields[gyr->fields[0]];
  EXPECT_EQ(g.logical_min, -32768);
  EXPECT_EQ(g.unit, 0U);
  EXPECT_EQ(g.unit_exponent, -1);
  const Field& t = d.fields[gyr->fields[1]];
  EXPECT_EQ(t.bit_offset, 48U);
  EXPECT_EQ(t.size, 32U);
  EXPECT_EQ(t.element_usage(0), sensor::kTimestamp);
  EXPECT_EQ(t.unit, 0x1001U);
  EXPECT_EQ(t.unit_exponent, -6);
  EXPECT_EQ(t.logical_max, 0x7FFFFFFF);
  EXPECT_EQ(t.collection_path, (std::vector<int>{0, 2}));
  EXPECT_EQ(d.find(ReportType::output, 1), nullptr);
  EXPECT_EQ(d.find(ReportType::input, 3), nullptr);
}

TEST(HidDescriptor, BuilderHubMatchesItsDocumentedLayout) {
  const ReportDescriptor d = parse_ok(sensor_hub_descriptor());
  const std::size_t expected_input_bytes[] = {13, 13, 9, 11};
  for (std::uint8_t id = 1; id <= 4; ++id) {
    const Report* in = d.find(ReportType::input, id);
    const Report* feat = d.find(ReportType::feature, id);
    ASSERT_NE(in, nullptr) << int{id};
    ASSERT_NE(feat, nullptr) << int{id};
    EXPECT_EQ(d.byte_length(*in, true), expected_input_bytes[id - 1]) << int{id};
    EXPECT_EQ(d.byte_length(*feat, true), 9U) << int{id};
    // State and event selectors are arrays of 7 and 17 usages.
    const Field& state = d.fields[in->fields.at(0)];
    EXPECT_FALSE(state.is_variable());
    EXPECT_EQ(state.usages.size(), 7U);
    EXPECT_EQ(state.usages.front(), 0x200800U);
    EXPECT_EQ(d.collections[static_cast<std::size_t>(state.collection_path.back())].type, 0x02);
  }
  // Compass flux came from Usage Minimum/Maximum and carries the null-state flag.
  const Report* mag = d.find(ReportType::input, 3);
  const Field& flux = d.fields[mag->fields.at(2)];
  EXPECT_EQ(flux.usages, (std::vector<std::uint32_t>{0x200485, 0x200486, 0x200487}));
  EXPECT_TRUE(flux.has_null_state());
  EXPECT_EQ(flux.unit, sensor::unit::kGauss);
  EXPECT_EQ(flux.bit_offset, 16U);
  // Gyro Push/Pop: the feature report of the compass has no unit left over.
  const Report* magf = d.find(ReportType::feature, 3);
  EXPECT_EQ(d.fields[magf->fields.at(2)].unit, 0U);
}

TEST(HidDescriptor, SignednessFollowsLinuxRules) {
  // Min 0, max 0xFF in one byte: unsigned 255.
  auto d = parse_ok(DescriptorBuilder{}
                        .usage_page(1)
                        .usage(0x30)
                        .item(1, 0x1, 0x00, 1)
                        .item(1, 0x2, 0xFF, 1)
                        .report_size(8)
                        .report_count(1)
                        .input(flags::variable)
                        .bytes());
  EXPECT_EQ(d.fields[0].logical_max, 255);
  EXPECT_FALSE(d.fields[0].is_signed());
  // Min -1 (0xFF), max 0xFF: the max is sign-extended to -1.
  d = parse_ok(DescriptorBuilder{}
                   .item(1, 0x1, 0xFF, 1)
                   .item(1, 0x2, 0xFF, 1)
                   .item(1, 0x3, 0x80, 1)
                   .item(1, 0x4, 0x80, 1)
                   .report_size(8)
                   .report_count(1)
                   .input(flags::variable)
                   .bytes());
  EXPECT_EQ(d.fields[0].logical_min, -1);
  EXPECT_EQ(d.fields[0].logical_max, -1);
  EXPECT_EQ(d.fields[0].physical_min, -128);
  EXPECT_EQ(d.fields[0].physical_max, -128);
  // Physical min 0 with max 0x8000 in two bytes: unsigned 32768.
  d = parse_ok(DescriptorBuilder{}
                   .item(1, 0x3, 0, 1)
                   .item(1, 0x4, 0x8000, 2)
                   .report_size(8)
                   .report_count(1)
                   .input(flags::variable)
                   .bytes());
  EXPECT_EQ(d.fields[0].physical_max, 32768);
  // The four-byte minimum is sign-extended: 0xFFFF8000 = -32768.
  d = parse_ok(DescriptorBuilder{}
                   .item(1, 0x1, 0xFFFF8000U, 4)
                   .item(1, 0x2, 0x7FFF, 2)
                   .report_size(16)
                   .report_count(1)
                   .input(flags::variable)
                   .bytes());
  EXPECT_EQ(d.fields[0].logical_min, -32768);
}

TEST(HidDescriptor, UnitExponentNibble) {
  const std::pair<std::uint32_t, std::int32_t> cases[] = {
      {0x00, 0}, {0x07, 7}, {0x08, -8}, {0x0E, -2}, {0x0F, -1}};
  for (auto [raw, expected] : cases) {
    auto d = parse_ok(DescriptorBuilder{}
                          .item(1, 0x5, raw, 1)
                          .report_size(8)
                          .report_count(1)
                          .input(flags::variable)
                          .bytes());
    EXPECT_EQ(d.fields[0].unit_exponent, expected) << raw;
  }
  // A value that does not fit in four bits is taken as a signed number.
  auto d = parse_ok(DescriptorBuilder{}
                        .item(1, 0x5, 0xFE, 1)
                        .report_size(8)
                        .report_count(1)
                        .input(flags::variable)
                        .bytes());
  EXPECT_EQ(d.fields[0].unit_exponent, -2);
  d = parse_ok(DescriptorBuilder{}
                   .item(1, 0x5, 0x20, 1)
                   .report_size(8)
                   .report_count(1)
                   .input(flags::variable)
                   .bytes());
  EXPECT_EQ(d.fields[0].unit_exponent, 32);
  // The builder writes exponents as the nibble.
  EXPECT_EQ(DescriptorBuilder{}.unit_exponent(-3).bytes(), (Bytes{0x55, 0x0D}));
}

TEST(HidDescriptor, UsagePagesAndExtendedUsages) {
  const auto d = parse_ok(DescriptorBuilder{}
                              .usage_page(0x01)
                              .usage(0x30)                 // 0x00010030
                              .usage_extended(0x00200453)  // carries page 0x20
                              .usage(0x31)                 // 0x00010031
                              .report_size(8)
                              .report_count(3)
                              .input(flags::variable)
                              .bytes());
  EXPECT_EQ(d.fields[0].usages, (std::vector<std::uint32_t>{0x00010030, 0x00200453, 0x00010031}));
  EXPECT_EQ(d.fields[0].element_usage(7), 0x00010031U);  // the last usage repeats
  // A Usage Page declared after 1/2-byte usages applies to them at the
  // main item (HID 1.11 §6.2.2.8)...
  const auto late = parse_ok(DescriptorBuilder{}
                                 .usage_page(0x01)
                                 .usage(0x30)
                                 .usage(0x31)
                                 .usage_page(0x20)
                                 .report_size(8)
                                 .report_count(2)
                                 .input(flags::variable)
                                 .bytes());
  EXPECT_EQ(late.fields[0].usages, (std::vector<std::uint32_t>{0x00200030, 0x00200031}));
  // ...but, as in Linux, only back to the first usage that already has it:
  // a page switch between usages keeps the earlier usages on their page.
  const auto mixed = parse_ok(DescriptorBuilder{}
                                  .usage_page(0x01)
                                  .usage(0x30)
                                  .usage_page(0x20)
                                  .usage(0x53)
                                  .report_size(8)
                                  .report_count(2)
                                  .input(flags::variable)
                                  .bytes());
  EXPECT_EQ(mixed.fields[0].usages, (std::vector<std::uint32_t>{0x00010030, 0x00200053}));
}

TEST(HidDescriptor, UsageRanges) {
  const auto d = parse_ok(DescriptorBuilder{}
                              .usage_page(0x09)
                              .usage_min(1)
                              .usage_max(8)
                              .logical_min(0)
                              .logical_max(1)
                              .report_size(1)
                              .report_count(8)
                              .input(flags::variable)
                              .usage(0x38)
                              .report_size(8)
                              .report_count(1)
                              .input(flags::variable)
                              .bytes());
  ASSERT_EQ(d.fields.size(), 2U);
  ASSERT_EQ(d.fields[0].usages.size(), 8U);
  EXPECT_EQ(d.fields[0].usages.front(), 0x00090001U);
  EXPECT_EQ(d.fields[0].usages.back(), 0x00090008U);
  // Locals reset after the main item: the second field has only its usage.
  EXPECT_EQ(d.fields[1].usages, (std::vector<std::uint32_t>{0x00090038}));
  EXPECT_EQ(d.fields[1].bit_offset, 8U);
  EXPECT_FALSE(d.numbered);
  // Maximum below minimum.
  const auto r = parse_bad(DescriptorBuilder{}.usage_min(8).usage_max(1).bytes());
  EXPECT_NE(r.error.find("below Usage Minimum"), std::string::npos) << r.error;
}

TEST(HidDescriptor, UsageRangePastTheLimitIsCutAsLinuxDoes) {
  // The Consumer Control collection of a BLE keyboard's report map: one
  // 16-bit usage code, Usage Minimum 0 … Usage Maximum 0xFFFF. Linux warns
  // "ignoring exceeding usage max" and keeps HID_MAX_USAGES (12288) usages.
  const Bytes consumer = {0x05, 0x0C, 0x09, 0x01, 0xA1, 0x01, 0x85, 0x02, 0x15,
                          0x00, 0x27, 0xFF, 0xFF, 0x00, 0x00, 0x19, 0x00, 0x2A,
                          0xFF, 0xFF, 0x75, 0x10, 0x95, 0x01, 0x81, 0x00, 0xC0};
  const auto d = parse_ok(consumer);
  ASSERT_EQ(d.fields.size(), 1U);
  ASSERT_EQ(d.fields[0].usages.size(), 12288U);
  EXPECT_EQ(d.fields[0].usages.front(), 0x000C0000U);
  EXPECT_EQ(d.fields[0].usages.back(), 0x000C2FFFU);
  EXPECT_EQ(d.fields[0].logical_max, 0xFFFF);
  ASSERT_EQ(d.warnings.size(), 1U);
  EXPECT_EQ(d.warnings[0].offset, 17U);  // the Usage Maximum item
  EXPECT_NE(
      d.warnings[0].message.find("65536 usages exceeds the limit of 12288; cut at 0x000c2fff"),
      std::string::npos)
      << d.warnings[0].message;
  // Usages already at the limit before the range: nothing left to cut to.
  DescriptorBuilder full;
  full.usage_min(0).usage_max(12287).usage_min(0).usage_max(5);
  const auto r = parse_bad(full.bytes());
  EXPECT_NE(r.error.find("no room for usage range"), std::string::npos) << r.error;
}

TEST(HidDescriptor, PushPopRestoresGlobals) {
  const auto d = parse_ok(DescriptorBuilder{}
                              .report_size(8)
                              .report_count(1)
                              .logical_min(-5)
                              .logical_max(5)
                              .push()
                              .report_size(4)
                              .logical_min(0)
                              .logical_max(15)
                              .input(flags::variable)
                              .pop()
                              .input(flags::variable)
                              .bytes());
  ASSERT_EQ(d.fields.size(), 2U);
  EXPECT_EQ(d.fields[0].size, 4U);
  EXPECT_EQ(d.fields[0].logical_max, 15);
  EXPECT_EQ(d.fields[1].size, 8U);
  EXPECT_EQ(d.fields[1].logical_min, -5);
  EXPECT_EQ(d.fields[1].bit_offset, 4U);
  auto r = parse_bad(DescriptorBuilder{}.push().pop().pop().bytes());
  EXPECT_EQ(r.error_offset, 2U);
  EXPECT_NE(r.error.find("Pop without a matching Push"), std::string::npos) << r.error;
}

TEST(HidDescriptor, ReportIdsSplitReportsAndIdZeroIsInvalid) {
  const auto d = parse_ok(DescriptorBuilder{}
                              .report_id(3)
                              .report_size(8)
                              .report_count(2)
                              .input(flags::variable)
                              .report_id(7)
                              .input(flags::variable)
                              .output(flags::variable)
                              .report_id(3)
                              .report_size(4)
                              .report_count(1)
                              .input(flags::constant)
                              .bytes());
  EXPECT_TRUE(d.numbered);
  ASSERT_EQ(d.reports.size(), 3U);
  EXPECT_EQ(d.find(ReportType::input, 3)->bit_length, 20U);
  EXPECT_EQ(d.byte_length(*d.find(ReportType::input, 3), true), 4U);
  EXPECT_EQ(d.find(ReportType::input, 7)->bit_length, 16U);
  EXPECT_EQ(d.find(ReportType::output, 7)->bit_length, 16U);
  EXPECT_TRUE(d.fields.back().is_constant());
  auto r = parse_bad(DescriptorBuilder{}.usage(1).item(1, 0x8, 0, 1).bytes());
  EXPECT_EQ(r.error_offset, 2U);
  EXPECT_NE(r.error.find("report id 0 is invalid"), std::string::npos) << r.error;
  // Fields before the first Report ID make the descriptor half numbered.
  r = parse_bad(DescriptorBuilder{}
                    .report_size(8)
                    .report_count(1)
                    .input(flags::variable)
                    .report_id(1)
                    .bytes());
  EXPECT_NE(r.error.find("before any Report ID"), std::string::npos) << r.error;
  r = parse_bad(DescriptorBuilder{}.item(1, 0x8, 0x100, 2).bytes());
  EXPECT_NE(r.error.find("does not fit"), std::string::npos) << r.error;
}

TEST(HidDescriptor, NestedCollectionsAndFlags) {
  const auto d = parse_ok(DescriptorBuilder{}
                              .usage_page(1)
                              .usage(0x02)
                              .collection(CollectionType::application)
                              .usage(0x01)
                              .collection(CollectionType::physical)
                              .collection(CollectionType::logical)
                              .report_size(1)
                              .report_count(3)
                              .input(flags::variable | flags::relative | flags::wrap |
                                     flags::nonlinear | flags::no_preferred | flags::null_state |
                                     flags::volatile_ | flags::buffered_bytes)
                              .end_collection()
                              .end_collection()
                              .end_collection()
                              .bytes());
  ASSERT_EQ(d.collections.size(), 3U);
  EXPECT_EQ(d.collections[2].parent, 1);
  EXPECT_EQ(d.collections[2].usage, 0U);  // no usage declared for it
  EXPECT_EQ(d.collections[1].usage, 0x00010001U);
  const Field& f = d.fields[0];
  EXPECT_EQ(f.collection_path, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(f.flags, 0x1FEU);
  EXPECT_TRUE(f.is_relative());
  EXPECT_TRUE(f.has_null_state());
}

TEST(HidDescriptor, DelimitersKeepTheFirstUsageSet) {
  const auto d = parse_ok(DescriptorBuilder{}
                              .usage_page(0x0C)
                              .delimiter(true)
                              .usage(0xE9)
                              .delimiter(false)
                              .delimiter(true)
                              .usage(0xEA)
                              .delimiter(false)
                              .report_size(1)
                              .report_count(1)
                              .input(flags::variable)
                              .bytes());
  EXPECT_EQ(d.fields[0].usages, (std::vector<std::uint32_t>{0x000C00E9}));
  auto r = parse_bad(DescriptorBuilder{}.delimiter(true).delimiter(true).bytes());
  EXPECT_NE(r.error.find("nested delimiter"), std::string::npos) << r.error;
  r = parse_bad(DescriptorBuilder{}.delimiter(false).bytes());
  EXPECT_NE(r.error.find("close delimiter"), std::string::npos) << r.error;
  r = parse_bad(DescriptorBuilder{}.delimiter(true).usage(1).bytes());
  EXPECT_NE(r.error.find("never closed"), std::string::npos) << r.error;
  r = parse_bad(
      DescriptorBuilder{}.delimiter(true).report_size(1).report_count(1).input(0).bytes());
  EXPECT_NE(r.error.find("inside an open delimiter"), std::string::npos) << r.error;
}

TEST(HidDescriptor, ItemSizesZeroOneTwoFour) {
  // Report Count given with 0, 1, 2 and 4 data bytes.
  const auto d = parse_ok(Bytes{0x75, 0x01,              // Report Size 1
                                0x94,                    // Report Count (0 bytes) = 0 -> no field
                                0x81, 0x02,              //
                                0x95, 0x02, 0x81, 0x02,  // 1 byte: 2
                                0x96, 0x03, 0x00, 0x81, 0x02,                // 2 bytes: 3
                                0x97, 0x04, 0x00, 0x00, 0x00, 0x81, 0x02});  // 4 bytes: 4
  ASSERT_EQ(d.fields.size(), 3U);
  EXPECT_EQ(d.fields[0].count, 2U);
  EXPECT_EQ(d.fields[1].count, 3U);
  EXPECT_EQ(d.fields[2].count, 4U);
  EXPECT_EQ(d.fields[2].bit_offset, 5U);
}

TEST(HidDescriptor, MalformedDescriptorsNameTheOffset) {
  struct Case {
    Bytes bytes;
    std::size_t offset;
    const char* needle;
  };
  const Case cases[] = {
      {{0x05, 0x01, 0xFE, 0x02, 0x10, 0xAA, 0xBB}, 2, "long item"},
      {{0x05, 0x01, 0xF3}, 2, "long item"},
      {{0x05, 0x01, 0x27, 0xFF, 0xFF}, 2, "needs 4 data bytes"},
      {{0xC0}, 0, "End Collection without an open collection"},
      {{0xA1, 0x01, 0xA1, 0x00, 0xC0}, 0, "unbalanced collections: 1 still open"},
      {{0xB4}, 0, "Pop without a matching Push"},
      {{0x76, 0x01, 0x01}, 0, "Report Size"},
      {{0x97, 0xFF, 0xFF, 0xFF, 0x7F}, 0, "Report Count"},
      {{0x07, 0x00, 0x00, 0x01, 0x00}, 0, "does not fit in 16 bits"},
      {{0xC4}, 0, "unknown global item tag"},
      {{0x75, 0xFF, 0x96, 0x00, 0x01, 0x81, 0x02, 0x81, 0x02, 0x81, 0x02}, 9, "beyond the limit"},
  };
  for (const Case& c : cases) {
    const ParseResult r = parse_report_descriptor(c.bytes);
    ASSERT_FALSE(r.ok()) << c.needle;
    EXPECT_EQ(r.error_offset, c.offset) << r.error;
    EXPECT_NE(r.error.find(c.needle), std::string::npos) << r.error;
    EXPECT_NE(r.error.find("offset " + std::to_string(c.offset)), std::string::npos) << r.error;
  }
}

TEST(HidDescriptor, LimitsStopAbsurdNesting) {
  DescriptorBuilder deep;
  for (int i = 0; i < 100; ++i) deep.collection(CollectionType::logical);
  auto r = parse_bad(deep.bytes());
  EXPECT_NE(r.error.find("nesting deeper"), std::string::npos) << r.error;
  DescriptorBuilder pushes;
  for (int i = 0; i < 40; ++i) pushes.push();
  r = parse_bad(pushes.bytes());
  EXPECT_NE(r.error.find("push depth"), std::string::npos) << r.error;
  // Every field repeating a large usage range: capped over the descriptor.
  DescriptorBuilder ranges;
  ranges.report_size(1).report_count(1);
  for (int i = 0; i < 40; ++i) ranges.usage_min(0).usage_max(9999).input(0);
  ParseLimits limits;
  limits.max_total_usages = 100000;
  const ParseResult capped = parse_report_descriptor(ranges.bytes(), limits);
  ASSERT_FALSE(capped.ok());
  EXPECT_NE(capped.error.find("over the whole descriptor"), std::string::npos) << capped.error;
  EXPECT_EQ(capped.error_offset, 4U + 10U * 7U + 5U);  // the 11th Input item (rounds of 7 bytes)
}

TEST(HidDescriptor, ReservedItemsAreSkippedAndCounted) {
  // 0x0C is type 3 (reserved), tag 0; 0xD0 is main tag 0xD (reserved).
  const auto d = parse_ok(Bytes{0x0C, 0xD0, 0x75, 0x08, 0x95, 0x01, 0x81, 0x02});
  EXPECT_EQ(d.ignored_items, 2U);
  EXPECT_EQ(d.fields.size(), 1U);
}

TEST(HidDescriptor, EmptyDescriptorHasNoReports) {
  const auto d = parse_ok({});
  EXPECT_TRUE(d.reports.empty());
  EXPECT_FALSE(d.numbered);
}

TEST(HidDescriptorBuilder, ChoosesShortestEncodings) {
  EXPECT_EQ(DescriptorBuilder{}.logical_min(0).logical_max(255).bytes(),
            (Bytes{0x15, 0x00, 0x25, 0xFF}));
  EXPECT_EQ(DescriptorBuilder{}.logical_min(-1).logical_max(255).bytes(),
            (Bytes{0x15, 0xFF, 0x26, 0xFF, 0x00}));
  EXPECT_EQ(DescriptorBuilder{}.logical_min(-32767).bytes(), (Bytes{0x16, 0x01, 0x80}));
  EXPECT_EQ(DescriptorBuilder{}.logical_max(0xFFFFFFFF).bytes(),
            (Bytes{0x27, 0xFF, 0xFF, 0xFF, 0xFF}));
  EXPECT_EQ(DescriptorBuilder{}.usage(0x030E).bytes(), (Bytes{0x0A, 0x0E, 0x03}));
  EXPECT_EQ(DescriptorBuilder{}.usage_extended(0x00200453).bytes(),
            (Bytes{0x0B, 0x53, 0x04, 0x20, 0x00}));
  EXPECT_EQ(DescriptorBuilder{}.unit(sensor::unit::kMetersPerSecondSquared).bytes(),
            (Bytes{0x66, 0x11, 0xE0}));
  EXPECT_EQ(DescriptorBuilder{}.unit(sensor::unit::kGauss).bytes(),
            (Bytes{0x67, 0x01, 0xE1, 0xF0, 0x00}));
  EXPECT_EQ(DescriptorBuilder{}.collection(CollectionType::application).end_collection().bytes(),
            (Bytes{0xA1, 0x01, 0xC0}));
  EXPECT_EQ(DescriptorBuilder{}
                .input(flags::variable)
                .feature(flags::variable | flags::buffered_bytes)
                .bytes(),
            (Bytes{0x81, 0x02, 0xB2, 0x02, 0x01}));
  // Push/pop restore the minimum the builder uses to pick max signedness.
  EXPECT_EQ(
      DescriptorBuilder{}.logical_min(-1).push().logical_min(0).pop().logical_max(200).bytes(),
      (Bytes{0x15, 0xFF, 0xA4, 0x15, 0x00, 0xB4, 0x26, 0xC8, 0x00}));
}

}  // namespace
}  // namespace demtrack::hid
