// Sensor descriptors that Linux reads although they are not as declared,
// each read the same way here with a warning (before: refused).
//  - The Device Orientation example of the HID Sensor Usages document
//    (HUTRR39) declares its quaternion as Input (Data, Array, Abs): four
//    16-bit elements, -32767..32767, unit exponent -2. Linux' sensor hub
//    finds fields by usage and reads their values whatever the flag.
//  - A laptop sensor hub declares its accelerometer axes with a negative
//    Logical Minimum and Logical Maximum FF FF FF FF, which parses as -1
//    (the maximum is signed when the minimum is): hid-core never checks the
//    range of a variable field, it only sign-extends.
// The bytes below are written from those descriptions, item by item.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "devices/hid/hid_sensor.hpp"

namespace demtrack::hid {
namespace {

using Bytes = std::vector<std::uint8_t>;

// Sensor page, Device Orientation (physical), sensor state and event as
// Array selectors, then the quaternion, also Array.
const Bytes kDeviceOrientation = {
    0x05, 0x20, 0x09, 0x8A, 0xA1, 0x00,  // Usage Page (Sensor), Device Orientation, Physical
    0x0A, 0x01, 0x02, 0xA1, 0x02,        //   Sensor State, Logical
    0x0A, 0x00, 0x08, 0x0A, 0x01, 0x08,  //     Undefined, Ready (selectors)
    0x15, 0x00, 0x25, 0x01, 0x75, 0x08, 0x95, 0x01,  //     0..1, 8 bits, 1
    0x81, 0x00, 0xC0,                                //     Input (Data, Array, Abs); End
    0x0A, 0x83, 0x04,                                //   Orientation Quaternion
    0x16, 0x01, 0x80, 0x26, 0xFF, 0x7F,              //   -32767..32767
    0x75, 0x10, 0x95, 0x04, 0x55, 0x0E,              //   16 bits, 4, exponent -2
    0x81, 0x00,                                      //   Input (Data, Array, Abs)
    0xC0,                                            // End Collection
};

TEST(HidSensorTolerance, ArrayQuaternionOfTheDeviceOrientationExampleIsRead) {
  const LayoutResult r = HidSensorLayout::from_descriptor(kDeviceOrientation);
  ASSERT_TRUE(r.layout.has_value()) << r.error.message;
  const HidSensorLayout& l = *r.layout;
  ASSERT_EQ(l.reports().size(), 1U);
  ASSERT_TRUE(l.reports()[0].quat.has_value());
  ASSERT_EQ(l.warnings().size(), 1U);
  EXPECT_EQ(l.warnings()[0].offset, 43U);
  EXPECT_NE(l.warnings()[0].message.find("quaternion field at descriptor offset 43 (report id 0) "
                                         "is declared Array; read as a variable field"),
            std::string::npos)
      << l.warnings()[0].message;
  // State 1, then x, y, z, w = 0, 0, 0.71, 0.71 (counts of 0.01).
  const Bytes report = {0x01, 0x00, 0x00, 0x00, 0x00, 0x47, 0x00, 0x47, 0x00};
  ImuSample s;
  CodecError e;
  ASSERT_TRUE(l.decode_input(report, s, e)) << e.message;
  ASSERT_TRUE(s.orientation.has_value());
  EXPECT_NEAR(s.orientation->w(), std::sqrt(0.5), 1e-9);  // normalised from (0.71, 0.71)
  EXPECT_NEAR(s.orientation->z(), std::sqrt(0.5), 1e-9);
  EXPECT_NEAR(s.orientation->x(), 0.0, 1e-12);
  // Encoding gives the same bytes back (the selector written as its default).
  const auto again = l.encode_input(0, s, e);
  ASSERT_TRUE(again.has_value()) << e.message;
  EXPECT_EQ(Bytes(again->begin() + 1, again->end()), Bytes(report.begin() + 1, report.end()));
}

// Accelerometer 3D, report id 1: X, Y, Z as 32-bit elements with Logical
// Minimum 0x80000001 and Logical Maximum FF FF FF FF, unit m/s², 10⁻³.
const Bytes kLaptopAccelerometer = {
    0x05, 0x20, 0x09, 0x73, 0xA1, 0x00,  // Sensor page, Accelerometer 3D, Physical
    0x85, 0x01,                          //   Report ID 1
    0x0A, 0x53, 0x04, 0x0A, 0x54, 0x04, 0x0A, 0x55, 0x04,  // Acceleration X, Y, Z
    0x17, 0x01, 0x00, 0x00, 0x80,                          //   Logical Minimum -2147483647
    0x27, 0xFF, 0xFF, 0xFF, 0xFF,                          //   Logical Maximum FF FF FF FF (-1)
    0x75, 0x20, 0x95, 0x03, 0x66, 0x11, 0xE0, 0x55, 0x0D,  //   32 bits, 3, m/s², 10⁻³
    0x81, 0x02,                                            //   Input (Data, Var, Abs)
    0xC0,
};

TEST(HidSensorTolerance, NegativeLogicalMaximumDoesNotRejectPositiveReadings) {
  const LayoutResult r = HidSensorLayout::from_descriptor(kLaptopAccelerometer);
  ASSERT_TRUE(r.layout.has_value()) << r.error.message;
  const HidSensorLayout& l = *r.layout;
  ASSERT_EQ(l.warnings().size(), 1U);
  EXPECT_NE(l.warnings()[0].message.find("declares logical range [-2147483647, -1], which "
                                         "excludes every positive value; read as "
                                         "[-2147483647, 2147483647]"),
            std::string::npos)
      << l.warnings()[0].message;
  // X = +1.5 m/s², Y = -0.25 m/s², Z = +9.81 m/s².
  const Bytes report = {0x01, 0xDC, 0x05, 0x00, 0x00, 0x06, 0xFF,
                        0xFF, 0xFF, 0x52, 0x26, 0x00, 0x00};
  ImuSample s;
  CodecError e;
  ASSERT_TRUE(l.decode_input(report, s, e)) << e.message;
  ASSERT_TRUE(s.accel.has_value());
  EXPECT_NEAR(s.accel->x(), 1.5, 1e-12);
  EXPECT_NEAR(s.accel->y(), -0.25, 1e-12);
  EXPECT_NEAR(s.accel->z(), 9.81, 1e-12);
}

TEST(HidSensorTolerance, AsDeclaredDescriptorsHaveNoWarning) {
  Bytes variable = kDeviceOrientation;
  variable[43 + 1] = 0x02;  // the quaternion's Input item: Data, Var, Abs
  const LayoutResult r = HidSensorLayout::from_descriptor(variable);
  ASSERT_TRUE(r.layout.has_value()) << r.error.message;
  EXPECT_TRUE(r.layout->warnings().empty());
}

}  // namespace
}  // namespace demtrack::hid
