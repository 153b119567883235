#include "devices/hid/hid_sensor.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "devices/hid/hid_bits.hpp"
#include "devices/hid/hid_sensor_usages.hpp"
#include "devices/hid_text.hpp"

namespace demtrack::hid {

namespace {

using text::cat;
using text::hex;

constexpr double kStandardGravity = 9.80665;  // m/s² per g
constexpr double kDegree = std::numbers::pi / 180.0;
constexpr double kMicroteslaPerGauss = 100.0;
constexpr int kMaxExponent = 18;

enum class Quantity : std::uint8_t { accel, gyro, mag, quat, timestamp };

const char* quantity_name(Quantity q) {
  switch (q) {
    case Quantity::accel: return "acceleration";
    case Quantity::gyro: return "angular velocity";
    case Quantity::mag: return "magnetic flux";
    case Quantity::quat: return "quaternion";
    case Quantity::timestamp: return "timestamp";
  }
  return "?";
}

// Which quantity and axis an input element's usage names.
bool classify(std::uint32_t usage, Quantity& q, int& axis) {
  using namespace sensor;
  if (usage >= kAccelerationX && usage <= kAccelerationZ) {
    q = Quantity::accel;
    axis = static_cast<int>(usage - kAccelerationX);
    return true;
  }
  if (usage >= kAngularVelocityX && usage <= kAngularVelocityZ) {
    q = Quantity::gyro;
    axis = static_cast<int>(usage - kAngularVelocityX);
    return true;
  }
  if (usage >= kMagneticFluxX && usage <= kMagneticFluxZ) {
    q = Quantity::mag;
    axis = static_cast<int>(usage - kMagneticFluxX);
    return true;
  }
  if (usage == kQuaternion) {
    q = Quantity::quat;
    axis = 0;
    return true;
  }
  if (usage == kTimestamp) {
    q = Quantity::timestamp;
    axis = 0;
    return true;
  }
  return false;
}

// SI units per count before the exponent, or nullopt for a unit we cannot convert.
std::optional<double> base_scale(Quantity q, std::uint32_t u) {
  using namespace sensor::unit;
  switch (q) {
    case Quantity::accel:
      if (u == kNone || u == kLinuxG) return kStandardGravity;
      if (u == kMetersPerSecondSquared || u == kLinuxMetersPerSecondSquared) return 1.0;
      return std::nullopt;
    case Quantity::gyro:
      if (u == kNone || u == kDegreesPerSecond || u == kLinuxDegreesPerSecond) return kDegree;
      if (u == kRadiansPerSecond || u == kLinuxRadiansPerSecond) return 1.0;
      return std::nullopt;
    case Quantity::mag:
      if (u == kNone) return 0.001 * kMicroteslaPerGauss;  // Linux default: milligauss
      if (u == kGauss || u == kLinuxGauss) return kMicroteslaPerGauss;
      return std::nullopt;
    case Quantity::quat:
      if (u == kNone) return 1.0;
      return std::nullopt;
    case Quantity::timestamp: return std::nullopt;  // handled in integer arithmetic
  }
  return std::nullopt;
}

std::int64_t pow10i(int p) {
  std::int64_t v = 1;
  for (int i = 0; i < p; ++i) v *= 10;
  return v;
}

SensorChannel channel_of(const Field& f, std::uint32_t element) {
  SensorChannel c;
  c.bit_offset = f.element_bit_offset(element);
  c.bits = f.size;
  c.is_signed = f.is_signed();
  c.null_state = f.has_null_state();
  c.logical_min = f.logical_min;
  c.logical_max = f.logical_max;
  return c;
}

std::string where(const Field& f) {
  return cat("field at descriptor offset ", f.offset, " (report id ", f.report_id, ")");
}

bool check_element(const Field& f, Quantity q, CodecError& e) {
  if (f.size == 0 || f.size > 64) {
    e = {DecodeError::unsupported,
         cat(quantity_name(q), " ", where(f), " has ", f.size, "-bit elements; 1..64 supported")};
    return false;
  }
  if (f.logical_min > f.logical_max) {
    e = {DecodeError::bad_descriptor, cat(quantity_name(q), " ", where(f), " has logical minimum ",
                                          f.logical_min, " above maximum ", f.logical_max)};
    return false;
  }
  if (f.unit_exponent < -kMaxExponent || f.unit_exponent > kMaxExponent) {
    e = {DecodeError::bad_descriptor,
         cat(quantity_name(q), " ", where(f), " has unit exponent ", f.unit_exponent)};
    return false;
  }
  return true;
}

// Linux reads sensor fields without checking their logical range, and only
// sign-extends when the minimum is negative. A negative minimum with a
// negative maximum (a 4-byte Logical Maximum FF FF FF FF is -1 then) would
// make every positive reading of an axis out of range: such a range bounds
// nothing above, so the maximum becomes the element's largest value.
void widen_negative_maximum(const Field& f, Quantity q, SensorChannel& c,
                            std::vector<DescriptorWarning>* warnings) {
  if (q == Quantity::timestamp || c.logical_min >= 0 || c.logical_max >= 0) return;
  const std::int64_t top = c.bits >= 64 ? std::numeric_limits<std::int64_t>::max()
                                        : (std::int64_t{1} << (c.bits - 1)) - 1;
  if (warnings != nullptr) {
    warnings->push_back(
        {f.offset, cat(quantity_name(q), " ", where(f), " declares logical range [", f.logical_min,
                       ", ", f.logical_max, "], which excludes every positive value; read as [",
                       f.logical_min, ", ", top, "] (Linux does not check the range)")});
  }
  c.logical_max = top;
}

struct Builder {
  SensorReport report;
  std::array<std::optional<SensorChannel>, 3> accel, gyro, mag;
  std::optional<std::array<SensorChannel, 4>> quat;
  std::optional<TimestampChannel> timestamp;
  int sensor_collection = -1;  // deepest collection on the first data field's path
};

bool place_axis(std::array<std::optional<SensorChannel>, 3>& axes, int axis, SensorChannel c,
                Quantity q, const Field& f, CodecError& e) {
  if (axes[static_cast<std::size_t>(axis)]) {
    e = {DecodeError::bad_descriptor,
         cat(quantity_name(q), " axis ", "XYZ"[axis], " appears twice in report id ", f.report_id,
             " (again in the ", where(f), ")")};
    return false;
  }
  axes[static_cast<std::size_t>(axis)] = c;
  return true;
}

bool finish_axes(const std::array<std::optional<SensorChannel>, 3>& axes, Quantity q,
                 std::uint8_t id, std::optional<std::array<SensorChannel, 3>>& out, CodecError& e) {
  const int n = (axes[0] ? 1 : 0) + (axes[1] ? 1 : 0) + (axes[2] ? 1 : 0);
  if (n == 0) return true;
  if (n != 3) {
    e = {DecodeError::unsupported,
         cat(quantity_name(q), " in input report id ", id, " has ", n, " of the 3 axes X/Y/Z")};
    return false;
  }
  out = std::array<SensorChannel, 3>{*axes[0], *axes[1], *axes[2]};
  return true;
}

bool read_channel(std::span<const std::uint8_t> data, const SensorChannel& c, std::int64_t& value,
                  bool& is_null, CodecError& e, const char* what) {
  std::uint64_t raw = 0;
  if (!extract_bits(data, c.bit_offset, c.bits, raw)) {
    e = {DecodeError::too_short, cat(what, " at bit ", c.bit_offset, " lies past the report")};
    return false;
  }
  if (c.is_signed) {
    value = sign_extend(raw, c.bits);
  } else if (raw > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())) {
    is_null = c.null_state;
    if (!is_null) {
      e = {DecodeError::out_of_range,
           cat(what, " raw value ", raw, " exceeds the logical maximum ", c.logical_max)};
    }
    return is_null;
  } else {
    value = static_cast<std::int64_t>(raw);
  }
  is_null = false;
  if (value < c.logical_min || value > c.logical_max) {
    if (c.null_state) {
      is_null = true;
      return true;
    }
    e = {DecodeError::out_of_range, cat(what, " value ", value, " outside the logical range [",
                                        c.logical_min, ", ", c.logical_max, "]")};
    return false;
  }
  return true;
}

// Count for an SI value: rounded, saturated to the logical range.
std::uint64_t to_count(const SensorChannel& c, double value) {
  const double counts = std::nearbyint(value / c.scale);
  std::int64_t v = 0;
  if (!(counts > static_cast<double>(c.logical_min))) {
    v = c.logical_min;
  } else if (!(counts < static_cast<double>(c.logical_max))) {
    v = c.logical_max;
  } else {
    v = static_cast<std::int64_t>(counts);
  }
  return static_cast<std::uint64_t>(v);
}

// What to write when a quantity is absent: the null value if the field
// has one (a value just outside the logical range that still fits).
std::uint64_t absent_count(const SensorChannel& c) {
  if (c.null_state) {
    const std::int64_t top = c.is_signed ? (c.bits >= 64 ? std::numeric_limits<std::int64_t>::max()
                                                         : (std::int64_t{1} << (c.bits - 1)) - 1)
                                         : (c.bits >= 63 ? std::numeric_limits<std::int64_t>::max()
                                                         : (std::int64_t{1} << c.bits) - 1);
    const std::int64_t bottom = c.is_signed
                                    ? (c.bits >= 64 ? std::numeric_limits<std::int64_t>::min()
                                                    : -(std::int64_t{1} << (c.bits - 1)))
                                    : 0;
    if (c.logical_max < top) return static_cast<std::uint64_t>(c.logical_max + 1);
    if (c.logical_min > bottom) return static_cast<std::uint64_t>(c.logical_min - 1);
  }
  const std::int64_t v =
      c.logical_min > 0 ? c.logical_min : (c.logical_max < 0 ? c.logical_max : 0);
  return static_cast<std::uint64_t>(v);
}

bool write(std::span<std::uint8_t> data, const SensorChannel& c, std::uint64_t count) {
  return insert_bits(data, c.bit_offset, c.bits, count);
}

}  // namespace

bool has_data(const ImuSample& s) {
  return s.accel.has_value() || s.gyro.has_value() || s.mag.has_value() ||
         s.orientation.has_value();
}

LayoutResult HidSensorLayout::from_descriptor(std::span<const std::uint8_t> descriptor,
                                              const LayoutOptions& options) {
  ParseResult parsed = parse_report_descriptor(descriptor, options.limits);
  if (!parsed.ok()) return LayoutResult{std::nullopt, {DecodeError::bad_descriptor, parsed.error}};
  return from_parsed(*parsed.descriptor, options);
}

LayoutResult HidSensorLayout::from_parsed(const ReportDescriptor& d, const LayoutOptions& options) {
  HidSensorLayout layout;
  layout.numbered_ = d.numbered;
  layout.warnings_ = d.warnings;
  CodecError e;
  auto fail = [&](CodecError err) { return LayoutResult{std::nullopt, std::move(err)}; };

  std::array<int, 5> occurrences{};
  for (const Report& report : d.reports) {
    if (report.type != ReportType::input) continue;
    Builder b;
    b.report.report_id = report.id;
    b.report.byte_length = d.byte_length(report, d.numbered);
    bool any = false;
    std::optional<Quantity> first;
    for (std::size_t fi : report.fields) {
      const Field& f = d.fields[fi];
      if (f.is_constant()) continue;
      // Fields are found by their usage, as Linux' sensor hub does: an
      // Array field (the selectors, but also the quaternion of the HID
      // Sensor Usages' own Device Orientation example) whose usage names
      // a measurement is read like a variable one.
      bool warned = false;  // one warning per field
      for (std::uint32_t i = 0; i < f.count; ++i) {
        Quantity q{};
        int axis = 0;
        if (!classify(f.element_usage(i), q, axis)) continue;
        if (!check_element(f, q, e)) return fail(e);
        if (!f.is_variable() && !warned) {
          layout.warnings_.push_back(
              {f.offset, cat(quantity_name(q), " ", where(f),
                             " is declared Array; read as a variable field by its usage, as "
                             "Linux does")});
        }
        std::vector<DescriptorWarning>* range_warnings = warned ? nullptr : &layout.warnings_;
        warned = true;
        if (!first) {
          first = q;
          // The sensor is the innermost physical/application collection
          // around its first data field (logical ones group selectors).
          for (int c : f.collection_path) {
            const std::uint8_t type = d.collections[static_cast<std::size_t>(c)].type;
            if (type == static_cast<std::uint8_t>(CollectionType::physical) ||
                type == static_cast<std::uint8_t>(CollectionType::application)) {
              b.sensor_collection = c;
            }
          }
          if (b.sensor_collection < 0 && !f.collection_path.empty())
            b.sensor_collection = f.collection_path.back();
        }
        any = true;
        SensorChannel c = channel_of(f, i);
        widen_negative_maximum(f, q, c, range_warnings);
        if (q == Quantity::timestamp) {
          if (b.timestamp) {
            return fail({DecodeError::bad_descriptor,
                         cat("two timestamps in input report id ", report.id)});
          }
          // Linux: no unit or seconds → s, its ms code → ms; then the exponent.
          int p = 0;
          using namespace sensor::unit;
          if (f.unit == kNone || f.unit == kSecond || f.unit == kLinuxSecond) {
            p = 9;
          } else if (f.unit == kLinuxMillisecond) {
            p = 6;
          } else {
            return fail({DecodeError::unsupported,
                         cat("timestamp ", where(f), " has unit ", hex(f.unit, 4))});
          }
          p += f.unit_exponent;
          TimestampChannel t;
          t.channel = c;
          if (p >= 0) {
            t.ns_multiplier = pow10i(p);
          } else {
            t.ns_divisor = pow10i(-p);
          }
          b.timestamp = t;
          continue;
        }
        const std::optional<double> base = base_scale(q, f.unit);
        if (!base) {
          return fail(
              {DecodeError::unsupported, cat(quantity_name(q), " ", where(f), " has unit ",
                                             hex(f.unit, 4), " which the codec cannot convert")});
        }
        c.scale = *base * std::pow(10.0, f.unit_exponent);
        if (q == Quantity::quat) {
          if (b.quat) {
            return fail({DecodeError::bad_descriptor,
                         cat("two quaternion fields in input report id ", report.id)});
          }
          if (f.count != 4 || f.usages.size() > 1) {
            return fail({DecodeError::unsupported, cat("quaternion ", where(f), " has ", f.count,
                                                       " elements; exactly 4 expected")});
          }
          std::array<SensorChannel, 4> qc{};
          for (std::uint32_t k = 0; k < 4; ++k) {
            SensorChannel ck = channel_of(f, k);
            widen_negative_maximum(f, q, ck, nullptr);  // warned for element 0
            ck.scale = c.scale;
            // Stored as (w, x, y, z).
            const std::uint32_t slot =
                options.quaternion_order == QuaternionOrder::xyzw ? (k + 1) % 4 : k;
            qc[slot] = ck;
          }
          b.quat = qc;
          break;  // the field's 4 elements are consumed
        }
        auto& axes = q == Quantity::accel ? b.accel : q == Quantity::gyro ? b.gyro : b.mag;
        if (!place_axis(axes, axis, c, q, f, e)) return fail(e);
      }
    }
    if (!any) continue;
    if (!finish_axes(b.accel, Quantity::accel, report.id, b.report.accel, e)) return fail(e);
    if (!finish_axes(b.gyro, Quantity::gyro, report.id, b.report.gyro, e)) return fail(e);
    if (!finish_axes(b.mag, Quantity::mag, report.id, b.report.mag, e)) return fail(e);
    b.report.quat = b.quat;
    b.report.timestamp = b.timestamp;
    const Quantity key = *first;
    b.report.sensor = static_cast<std::uint8_t>(occurrences[static_cast<std::size_t>(key)]++);

    // The report interval property of the same sensor collection.
    if (b.sensor_collection >= 0) {
      for (const Report& fr : d.reports) {
        if (fr.type != ReportType::feature) continue;
        for (std::size_t fi : fr.fields) {
          const Field& f = d.fields[fi];
          if (f.is_constant()) continue;  // found by usage, Array or not (see above)
          bool in_sensor = false;
          for (int c : f.collection_path) in_sensor = in_sensor || c == b.sensor_collection;
          if (!in_sensor) continue;
          for (std::uint32_t i = 0; i < f.count; ++i) {
            if (f.element_usage(i) != sensor::kReportInterval) continue;
            if (b.report.report_interval) {
              return fail(
                  {DecodeError::bad_descriptor,
                   cat("two report intervals for the sensor of input report id ", report.id)});
            }
            if (!check_element(f, Quantity::timestamp, e)) return fail(e);
            ReportIntervalProperty prop;
            prop.report_id = fr.id;
            prop.byte_length = d.byte_length(fr, true);
            prop.channel = channel_of(f, i);
            using namespace sensor::unit;
            double base = 0.0;
            if (f.unit == kNone || f.unit == kLinuxMillisecond) {
              base = 1e-3;  // Linux: the report interval defaults to ms
            } else if (f.unit == kSecond || f.unit == kLinuxSecond) {
              base = 1.0;
            } else {
              return fail({DecodeError::unsupported,
                           cat("report interval ", where(f), " has unit ", hex(f.unit, 4))});
            }
            prop.channel.scale = base * std::pow(10.0, f.unit_exponent);
            b.report.report_interval = prop;
          }
        }
      }
    }
    layout.index_[report.id] = static_cast<int>(layout.reports_.size());
    layout.reports_.push_back(b.report);  // trivially copyable
  }
  if (layout.reports_.empty()) {
    return fail({DecodeError::bad_descriptor,
                 "descriptor has no input report with acceleration, angular velocity, magnetic "
                 "flux, quaternion "
                 "or timestamp fields"});
  }
  return LayoutResult{std::move(layout), {}};
}

bool HidSensorLayout::decode_input(std::span<const std::uint8_t> bytes, ImuSample& out,
                                   CodecError& e) const {
  if (bytes.empty()) {
    e = {DecodeError::too_short, "empty input report"};
    return false;
  }
  const std::uint8_t id = numbered_ ? bytes[0] : 0;
  const SensorReport* r = find(id);
  if (r == nullptr) {
    e = {DecodeError::unknown_id,
         cat("input report id ", id, " carries no sensor data in this descriptor")};
    return false;
  }
  if (bytes.size() < r->byte_length) {
    e = {DecodeError::too_short,
         cat("input report id ", id, ": ", bytes.size(), " bytes, expected ", r->byte_length)};
    return false;
  }
  if (bytes.size() > r->byte_length) {
    e = {DecodeError::too_long,
         cat("input report id ", id, ": ", bytes.size(), " bytes, expected ", r->byte_length)};
    return false;
  }
  const std::span<const std::uint8_t> data = bytes.subspan(numbered_ ? 1 : 0);
  out.sensor = r->sensor;
  out.device_ns.reset();
  out.accel.reset();
  out.gyro.reset();
  out.mag.reset();
  out.orientation.reset();

  auto vec3 = [&](const std::array<SensorChannel, 3>& ch, std::optional<Eigen::Vector3d>& dst,
                  const char* what) {
    Eigen::Vector3d v;
    for (int k = 0; k < 3; ++k) {
      std::int64_t raw = 0;
      bool is_null = false;
      if (!read_channel(data, ch[static_cast<std::size_t>(k)], raw, is_null, e, what)) return false;
      if (is_null) return true;  // the whole vector is absent
      v[k] = static_cast<double>(raw) * ch[static_cast<std::size_t>(k)].scale;
    }
    dst = v;
    return true;
  };
  if (r->accel && !vec3(*r->accel, out.accel, "acceleration")) return false;
  if (r->gyro && !vec3(*r->gyro, out.gyro, "angular velocity")) return false;
  if (r->mag && !vec3(*r->mag, out.mag, "magnetic flux")) return false;
  out.mag_unit = MagUnit::microtesla;
  if (r->quat) {
    std::array<double, 4> q{};
    bool absent = false;
    for (std::size_t k = 0; k < 4 && !absent; ++k) {
      std::int64_t raw = 0;
      bool is_null = false;
      if (!read_channel(data, (*r->quat)[k], raw, is_null, e, "quaternion")) return false;
      absent = is_null;
      q[k] = static_cast<double>(raw) * (*r->quat)[k].scale;
    }
    if (!absent) {
      Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
      const double n = quat.norm();
      if (!(n > 1e-6) || !std::isfinite(n)) {
        e = {DecodeError::out_of_range, cat("input report id ", id, ": quaternion of norm ", n)};
        return false;
      }
      quat.coeffs() /= n;
      out.orientation = quat;
      out.frame = EarthFrame::enu;
    }
  }
  if (r->timestamp) {
    std::int64_t raw = 0;
    bool is_null = false;
    if (!read_channel(data, r->timestamp->channel, raw, is_null, e, "timestamp")) return false;
    if (!is_null) {
      const std::int64_t m = r->timestamp->ns_multiplier;
      if (m > 1 && (raw > std::numeric_limits<std::int64_t>::max() / m ||
                    raw < std::numeric_limits<std::int64_t>::min() / m)) {
        e = {DecodeError::out_of_range, cat("timestamp ", raw, " overflows 64-bit nanoseconds")};
        return false;
      }
      out.device_ns = raw * m / r->timestamp->ns_divisor;
    }
  }
  return true;
}

std::optional<std::vector<std::uint8_t>> HidSensorLayout::encode_input(std::uint8_t report_id,
                                                                       const ImuSample& s,
                                                                       CodecError& e) const {
  const SensorReport* r = find(report_id);
  if (r == nullptr) {
    e = {DecodeError::unknown_id, cat("no sensor input report with id ", report_id)};
    return std::nullopt;
  }
  std::vector<std::uint8_t> out(r->byte_length, 0);
  if (numbered_) out[0] = report_id;
  const std::span<std::uint8_t> data = std::span<std::uint8_t>(out).subspan(numbered_ ? 1 : 0);

  auto vec3 = [&](const std::array<SensorChannel, 3>& ch, const std::optional<Eigen::Vector3d>& v,
                  const char* what) {
    for (int k = 0; k < 3; ++k) {
      const SensorChannel& c = ch[static_cast<std::size_t>(k)];
      if (v && !std::isfinite((*v)[k])) {
        e = {DecodeError::non_finite, cat(what, " component ", k, " is not finite")};
        return false;
      }
      write(data, c, v ? to_count(c, (*v)[k]) : absent_count(c));
    }
    return true;
  };
  if (r->accel && !vec3(*r->accel, s.accel, "acceleration")) return std::nullopt;
  if (r->gyro && !vec3(*r->gyro, s.gyro, "angular velocity")) return std::nullopt;
  if (r->mag) {
    if (s.mag && s.mag_unit != MagUnit::microtesla) {
      e = {DecodeError::unsupported,
           "magnetic field in normalized units cannot be encoded as HID magnetic flux"};
      return std::nullopt;
    }
    if (!vec3(*r->mag, s.mag, "magnetic flux")) return std::nullopt;
  }
  if (r->quat) {
    const auto& o = s.orientation;
    const std::array<double, 4> q =
        o ? std::array<double, 4>{o->w(), o->x(), o->y(), o->z()} : std::array<double, 4>{};
    bool all_zero = true;
    for (std::size_t k = 0; k < 4; ++k) {
      const SensorChannel& c = (*r->quat)[k];
      if (o && !std::isfinite(q[k])) {
        e = {DecodeError::non_finite, "orientation quaternion is not finite"};
        return std::nullopt;
      }
      const std::uint64_t count = o ? to_count(c, q[k]) : absent_count(c);
      all_zero = all_zero && count == 0;
      write(data, c, count);
    }
    if (o && all_zero) {
      // A field too coarse for this rotation: every element rounds to 0,
      // which no decoder can turn back into a rotation.
      e = {DecodeError::out_of_range,
           "orientation quaternion rounds to zero at this field's resolution"};
      return std::nullopt;
    }
  }
  if (r->timestamp) {
    const SensorChannel& c = r->timestamp->channel;
    if (s.device_ns) {
      // Exact integer conversion back to counts (rounded to nearest).
      const std::int64_t m = r->timestamp->ns_multiplier;
      const std::int64_t dv = r->timestamp->ns_divisor;
      std::int64_t counts =
          m > 1 ? (*s.device_ns + (*s.device_ns >= 0 ? m / 2 : -m / 2)) / m : *s.device_ns;
      if (dv > 1) {
        counts = (counts > std::numeric_limits<std::int64_t>::max() / dv)
                     ? std::numeric_limits<std::int64_t>::max()
                     : counts * dv;
      }
      counts = std::clamp(counts, c.logical_min, c.logical_max);
      write(data, c, static_cast<std::uint64_t>(counts));
    } else {
      write(data, c, absent_count(c));
    }
  }
  return out;
}

std::vector<std::vector<std::uint8_t>> HidSensorLayout::encode(const ImuSample& s) const {
  std::vector<std::vector<std::uint8_t>> out;
  for (const SensorReport& r : reports_) {
    if (r.sensor != s.sensor) continue;
    const bool carries =
        (r.accel && s.accel) || (r.gyro && s.gyro) || (r.mag && s.mag) || (r.quat && s.orientation);
    if (!carries) continue;
    CodecError e;
    if (auto bytes = encode_input(r.report_id, s, e)) out.push_back(std::move(*bytes));
  }
  return out;
}

std::optional<std::vector<std::uint8_t>> HidSensorLayout::encode_report_interval(
    std::uint8_t input_report_id, std::int64_t interval_ns, CodecError& e,
    std::span<const std::uint8_t> current) const {
  const SensorReport* r = find(input_report_id);
  if (r == nullptr || !r->report_interval) {
    e = {DecodeError::unknown_id,
         cat("no report interval property for input report id ", input_report_id)};
    return std::nullopt;
  }
  const ReportIntervalProperty& p = *r->report_interval;
  std::vector<std::uint8_t> out(p.byte_length, 0);
  if (!current.empty()) {
    if (current.size() != p.byte_length || current[0] != p.report_id) {
      e = {DecodeError::bad_length,
           cat("current feature report: ", current.size(), " bytes with id ",
               current.empty() ? 0 : current[0], ", expected ", p.byte_length, " bytes with id ",
               p.report_id)};
      return std::nullopt;
    }
    out.assign(current.begin(), current.end());
  }
  out[0] = p.report_id;
  if (interval_ns < 0) {
    e = {DecodeError::out_of_range, cat("report interval ", interval_ns, " ns is negative")};
    return std::nullopt;
  }
  write(std::span<std::uint8_t>(out).subspan(1), p.channel,
        to_count(p.channel, static_cast<double>(interval_ns) * 1e-9));
  return out;
}

std::optional<std::int64_t> HidSensorLayout::decode_report_interval(
    std::uint8_t input_report_id, std::span<const std::uint8_t> feature, CodecError& e) const {
  const SensorReport* r = find(input_report_id);
  if (r == nullptr || !r->report_interval) {
    e = {DecodeError::unknown_id,
         cat("no report interval property for input report id ", input_report_id)};
    return std::nullopt;
  }
  const ReportIntervalProperty& p = *r->report_interval;
  if (feature.empty() || feature[0] != p.report_id) {
    e = {DecodeError::unknown_id, cat("feature report id ", feature.empty() ? -1 : int{feature[0]},
                                      ", expected ", p.report_id)};
    return std::nullopt;
  }
  if (feature.size() != p.byte_length) {
    e = {feature.size() < p.byte_length ? DecodeError::too_short : DecodeError::too_long,
         cat("feature report id ", p.report_id, ": ", feature.size(), " bytes, expected ",
             p.byte_length)};
    return std::nullopt;
  }
  std::int64_t raw = 0;
  bool is_null = false;
  if (!read_channel(feature.subspan(1), p.channel, raw, is_null, e, "report interval"))
    return std::nullopt;
  if (is_null) {
    e = {DecodeError::out_of_range, "report interval holds its null value"};
    return std::nullopt;
  }
  const double ns = std::nearbyint(static_cast<double>(raw) * p.channel.scale * 1e9);
  if (!(ns >= 0.0 && ns < 9.2e18)) {
    e = {DecodeError::out_of_range,
         cat("report interval ", raw, " counts is not a usable duration")};
    return std::nullopt;
  }
  return static_cast<std::int64_t>(ns);
}

void HidSensorDecoder::decode(const Packet& packet, SampleSink& sink) {
  CodecError e;
  if (packet.kind == PacketKind::hid_input) {
    if (!layout_.decode_input(packet.bytes, scratch_, e)) {
      errors_.count(e.kind, std::move(e.message));
      return;
    }
    if (!has_data(scratch_) && !scratch_.device_ns) return;  // all fields null: nothing measured
    scratch_.device_id = packet.device_id;
    scratch_.host_ns = packet.t_ns;
    sink.on_imu(scratch_);
    return;
  }
  if (packet.kind == PacketKind::hid_feature) {
    if (packet.bytes.empty()) {
      errors_.count(DecodeError::too_short, "empty feature report");
      return;
    }
    for (std::size_t i = 0; i < layout_.reports().size(); ++i) {
      const SensorReport& r = layout_.reports()[i];
      if (!r.report_interval || r.report_interval->report_id != packet.bytes[0]) continue;
      if (auto ns = layout_.decode_report_interval(r.report_id, packet.bytes, e)) {
        intervals_[i] = *ns;
      } else {
        errors_.count(e.kind, std::move(e.message));
      }
      return;
    }
    errors_.count(DecodeError::unknown_id,
                  text::cat("feature report id ", packet.bytes[0], " carries no report interval"));
    return;
  }
  errors_.count(DecodeError::unsupported, "hid-sensor decodes HID input and feature reports only");
}

}  // namespace demtrack::hid
