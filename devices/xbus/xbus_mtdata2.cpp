#include "devices/xbus/xbus_mtdata2.hpp"

#include <array>
#include <bit>
#include <cmath>
#include <limits>

#include "devices/xbus/xbus_bytes.hpp"

namespace demtrack::xbus {

namespace {

constexpr double kTwo20 = 1048576.0;     // 2^20
constexpr double kTwo32 = 4294967296.0;  // 2^32
constexpr double kDegPerRad = 180.0 / 3.14159265358979323846;
// A device sends unit quaternions and rotation matrices; quantisation
// (fp12.20, float32) leaves a tiny error we renormalise away. Anything
// further off is corrupt data, not rounding.
constexpr double kUnitTolerance = 1e-2;

struct TypeInfo {
  DataType type;
  std::string_view name;
  std::size_t elements;  // 0 = integer type
  std::size_t int_size;  // bytes of integer types
  bool earth_framed;
};

constexpr TypeInfo kTypes[] = {
    {DataType::packet_counter, "packet_counter", 0, 2, false},
    {DataType::sample_time_fine, "sample_time_fine", 0, 4, false},
    {DataType::sample_time_coarse, "sample_time_coarse", 0, 4, false},
    {DataType::quaternion, "quaternion", 4, 0, true},
    {DataType::rotation_matrix, "rotation_matrix", 9, 0, true},
    {DataType::euler, "euler", 3, 0, true},
    {DataType::delta_v, "delta_v", 3, 0, false},
    {DataType::acceleration, "acceleration", 3, 0, false},
    {DataType::free_acceleration, "free_acceleration", 3, 0, true},
    {DataType::rate_of_turn, "rate_of_turn", 3, 0, false},
    {DataType::delta_q, "delta_q", 4, 0, false},
    {DataType::magnetic_field, "magnetic_field", 3, 0, false},
    {DataType::status_byte, "status_byte", 0, 1, false},
    {DataType::status_word, "status_word", 0, 4, false},
};

// kTypes' index by a type's upper 12 bits (kNoType: none): every item of every
// MTData2 message is looked up, so by table rather than by search.
constexpr bool type_low_bits_clear() {
  for (const auto& t : kTypes)
    if ((static_cast<std::uint16_t>(t.type) & 0x000F) != 0) return false;
  return true;
}
static_assert(type_low_bits_clear(), "kTypeIndex keys the types by their upper 12 bits");
constexpr std::size_t kTypeSlots = std::size_t{1} << 12;
constexpr std::uint8_t kNoType = 0xFF;
static_assert(std::size(kTypes) < kNoType);
constexpr std::array<std::uint8_t, kTypeSlots> kTypeIndex = [] {
  std::array<std::uint8_t, kTypeSlots> index{};
  index.fill(kNoType);
  for (std::size_t i = 0; i < std::size(kTypes); ++i)
    index[static_cast<std::uint16_t>(kTypes[i].type) >> 4] = static_cast<std::uint8_t>(i);
  return index;
}();

const TypeInfo* find_type(std::uint16_t type_bits) {
  if ((type_bits & 0x000F) != 0) return nullptr;  // no type has these bits
  const std::uint8_t i = kTypeIndex[type_bits >> 4];
  return i == kNoType ? nullptr : &kTypes[i];
}

const TypeInfo& info(DataType t) {
  const TypeInfo* i = find_type(static_cast<std::uint16_t>(t));
  return i != nullptr ? *i : kTypes[0];
}

std::optional<EarthFrame> frame_from_bits(std::uint16_t bits) {
  switch (bits & kFrameMask) {
    case 0x0: return EarthFrame::enu;
    case 0x4: return EarthFrame::ned;
    case 0x8: return EarthFrame::nwu;
    default: return std::nullopt;
  }
}

std::string hex4(unsigned v) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string s = "0x0000";
  for (int i = 0; i < 4; ++i) s[5 - i] = kDigits[(v >> (4 * i)) & 0xF];
  return s;
}

// Reads one element; false if it is not finite.
bool read_element(const std::uint8_t* p, Precision prec, double& out) {
  switch (prec) {
    case Precision::float32: out = std::bit_cast<float>(load_be32(p)); break;
    case Precision::fp1220: out = from_fp1220(static_cast<std::int32_t>(load_be32(p))); break;
    case Precision::fp1632: {
      const std::uint64_t frac = load_be32(p);
      const auto integer = static_cast<std::int16_t>(load_be16(p + 4));
      out = from_fp1632(static_cast<std::int64_t>(integer) * (std::int64_t{1} << 32) +
                        static_cast<std::int64_t>(frac));
      break;
    }
    case Precision::float64: out = std::bit_cast<double>(load_be64(p)); break;
  }
  return std::isfinite(out);
}

// Appends one element; false if it cannot be represented.
bool write_element(double x, Precision prec, std::vector<std::uint8_t>& out) {
  if (!std::isfinite(x)) return false;
  switch (prec) {
    case Precision::float32: {
      const auto f = static_cast<float>(x);
      if (!std::isfinite(f)) return false;
      store_be32(std::bit_cast<std::uint32_t>(f), out);
      return true;
    }
    case Precision::fp1220: {
      const auto r = to_fp1220(x);
      if (!r) return false;
      store_be32(static_cast<std::uint32_t>(*r), out);
      return true;
    }
    case Precision::fp1632: {
      const auto r = to_fp1632(x);
      if (!r) return false;
      const auto u = static_cast<std::uint64_t>(*r);
      store_be32(static_cast<std::uint32_t>(u), out);
      store_be16(static_cast<std::uint16_t>(u >> 32), out);
      return true;
    }
    case Precision::float64: store_be64(std::bit_cast<std::uint64_t>(x), out); return true;
  }
  return false;
}

// Rotation taking earth-frame `from` coordinates to earth-frame `to`.
Eigen::Matrix3d earth_to_enu(EarthFrame f) {
  Eigen::Matrix3d m;
  switch (f) {
    case EarthFrame::enu: m.setIdentity(); break;
    case EarthFrame::ned: m << 0, 1, 0, 1, 0, 0, 0, 0, -1; break;  // (n,e,d) -> (e,n,u)
    case EarthFrame::nwu: m << 0, -1, 0, 1, 0, 0, 0, 0, 1; break;  // (n,w,u) -> (e,n,u)
  }
  return m;
}

Eigen::Matrix3d frame_change(EarthFrame from, EarthFrame to) {
  return earth_to_enu(to).transpose() * earth_to_enu(from);
}

Eigen::Quaterniond euler_to_quaternion(double roll_deg, double pitch_deg, double yaw_deg) {
  const Eigen::AngleAxisd r(roll_deg / kDegPerRad, Eigen::Vector3d::UnitX());
  const Eigen::AngleAxisd p(pitch_deg / kDegPerRad, Eigen::Vector3d::UnitY());
  const Eigen::AngleAxisd y(yaw_deg / kDegPerRad, Eigen::Vector3d::UnitZ());
  return Eigen::Quaterniond(y * p * r);
}

Eigen::Vector3d quaternion_to_euler_deg(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d m = q.toRotationMatrix();
  const double roll = std::atan2(m(2, 1), m(2, 2));
  const double pitch = std::asin(std::clamp(-m(2, 0), -1.0, 1.0));
  const double yaw = std::atan2(m(1, 0), m(0, 0));
  return Eigen::Vector3d(roll, pitch, yaw) * kDegPerRad;
}

// Normalises a quaternion read from the wire; false when its norm is so
// far from 1 that it is not a rounding effect.
bool unit_quaternion(const double* v, Eigen::Quaterniond& q) {
  q = Eigen::Quaterniond(v[0], v[1], v[2], v[3]);
  const double n = q.norm();
  if (!(std::abs(n - 1.0) <= kUnitTolerance)) return false;
  q.coeffs() /= n;
  return true;
}

}  // namespace

bool is_floating(DataType t) { return info(t).elements != 0; }
bool is_earth_framed(DataType t) { return info(t).earth_framed; }
std::size_t element_count(DataType t) { return info(t).elements; }
std::string_view to_string(DataType t) { return info(t).name; }

std::optional<DataType> data_type_from_string(std::string_view name) {
  for (const auto& t : kTypes) {
    if (t.name == name) return t.type;
  }
  return std::nullopt;
}

std::string_view to_string(Precision p) {
  switch (p) {
    case Precision::float32: return "float32";
    case Precision::fp1220: return "fp1220";
    case Precision::fp1632: return "fp1632";
    case Precision::float64: return "float64";
  }
  return "unknown";
}

std::optional<Precision> precision_from_string(std::string_view name) {
  for (const auto p :
       {Precision::float32, Precision::fp1220, Precision::fp1632, Precision::float64}) {
    if (to_string(p) == name) return p;
  }
  return std::nullopt;
}

std::uint16_t OutputItem::data_id() const {
  auto id = static_cast<std::uint16_t>(type);
  if (is_floating(type)) {
    id = static_cast<std::uint16_t>(id | static_cast<std::uint16_t>(precision));
    if (is_earth_framed(type)) id = static_cast<std::uint16_t>(id | frame_bits(frame));
  }
  return id;
}

std::vector<std::uint8_t> encode_output_configuration(const OutputConfiguration& config) {
  std::vector<std::uint8_t> out;
  out.reserve(config.items.size() * 4);
  for (const auto& item : config.items) {
    store_be16(item.data_id(), out);
    store_be16(item.rate_hz, out);
  }
  return out;
}

std::optional<OutputConfiguration> decode_output_configuration(std::span<const std::uint8_t> data,
                                                               std::string& error) {
  if (data.size() % 4 != 0) {
    error = "output configuration length " + std::to_string(data.size()) +
            " is not a multiple of 4 (DataID u16, frequency u16 pairs)";
    return std::nullopt;
  }
  if (data.size() / 4 > kMaxOutputItems) {
    error = "output configuration has " + std::to_string(data.size() / 4) +
            " items, at most 32 allowed";
    return std::nullopt;
  }
  OutputConfiguration config;
  for (std::size_t i = 0; i < data.size(); i += 4) {
    const std::uint16_t id = load_be16(&data[i]);
    const TypeInfo* t = find_type(id & kTypeMask);
    if (t == nullptr) {
      error = "output configuration names unknown data id " + hex4(id);
      return std::nullopt;
    }
    OutputItem item;
    item.type = t->type;
    item.rate_hz = load_be16(&data[i + 2]);
    if (t->elements != 0) {
      item.precision = static_cast<Precision>(id & kFormatMask);
      if (t->earth_framed) {
        const auto f = frame_from_bits(id);
        if (!f) {
          error = "output configuration data id " + hex4(id) + " has invalid frame bits 0xc";
          return std::nullopt;
        }
        item.frame = *f;
      }
    }
    if (item.data_id() != id) {
      error = "output configuration data id " + hex4(id) + " sets format/frame bits its type " +
              std::string(t->name) + " does not have";
      return std::nullopt;
    }
    config.items.push_back(item);
  }
  return config;
}

double from_fp1220(std::int32_t raw) { return static_cast<double>(raw) / kTwo20; }

std::optional<std::int32_t> to_fp1220(double x) {
  if (!std::isfinite(x)) return std::nullopt;
  const double r = std::nearbyint(x * kTwo20);
  if (r < -2147483648.0 || r > 2147483647.0) return std::nullopt;
  return static_cast<std::int32_t>(r);
}

double from_fp1632(std::int64_t raw48) { return static_cast<double>(raw48) / kTwo32; }

std::optional<std::int64_t> to_fp1632(double x) {
  if (!std::isfinite(x)) return std::nullopt;
  const double r = std::nearbyint(x * kTwo32);
  constexpr double kLimit = 140737488355328.0;  // 2^47
  if (r < -kLimit || r >= kLimit) return std::nullopt;
  return static_cast<std::int64_t>(r);
}

ImuStatus status_from_word(std::uint32_t word) {
  ImuStatus s;
  s.raw = word;
  s.orientation_valid = (word & (1U << 1)) != 0;
  s.clipping_acc = (word & (0x7U << 8)) != 0;
  s.clipping_gyro = (word & (0x7U << 11)) != 0;
  s.clipping_mag = (word & (0x7U << 14)) != 0;
  return s;
}

bool decode_mtdata2(std::span<const std::uint8_t> payload, ImuSample& out, DecodeErrors& errors) {
  std::optional<Eigen::Quaterniond> q_quat;
  std::optional<Eigen::Quaterniond> q_matrix;
  std::optional<Eigen::Quaterniond> q_euler;
  std::optional<std::uint32_t> fine;
  std::optional<std::uint32_t> coarse;
  std::optional<EarthFrame> frame;
  bool status_from_full_word = false;
  ImuSample s;

  std::size_t pos = 0;
  while (pos < payload.size()) {
    if (payload.size() - pos < 3) {
      errors.count(DecodeError::too_short,
                   "MTData2: " + std::to_string(payload.size() - pos) +
                       " trailing bytes, an item header needs 3 (DataID u16, size u8)");
      return false;
    }
    const std::uint16_t id = load_be16(&payload[pos]);
    const std::size_t size = payload[pos + 2];
    pos += 3;
    if (payload.size() - pos < size) {
      errors.count(DecodeError::bad_length, "MTData2: item " + hex4(id) + " declares " +
                                                std::to_string(size) + " bytes, only " +
                                                std::to_string(payload.size() - pos) + " remain");
      return false;
    }
    const std::uint8_t* d = payload.data() + pos;
    pos += size;

    const TypeInfo* t = find_type(id & kTypeMask);
    if (t == nullptr) {
      errors.count(DecodeError::unknown_id, "MTData2: unknown data id " + hex4(id) + " skipped (" +
                                                std::to_string(size) + " bytes)");
      continue;
    }
    if (t->elements == 0) {
      if (size != t->int_size) {
        errors.count(DecodeError::bad_length, "MTData2: " + std::string(t->name) + " has " +
                                                  std::to_string(size) + " bytes, expected " +
                                                  std::to_string(t->int_size));
        return false;
      }
      const std::uint32_t v = t->int_size == 1   ? d[0]
                              : t->int_size == 2 ? load_be16(d)
                                                 : load_be32(d);
      switch (t->type) {
        case DataType::packet_counter: s.counter = v; break;
        case DataType::sample_time_fine: fine = v; break;
        case DataType::sample_time_coarse: coarse = v; break;
        case DataType::status_word:
          s.status = status_from_word(v);
          status_from_full_word = true;
          break;
        case DataType::status_byte:
          // The StatusWord's low byte (self-test, orientation valid, GPS,
          // no-rotation); the whole word wins when a message has both.
          if (!status_from_full_word) s.status = status_from_word(v);
          break;
        default: break;
      }
      continue;
    }

    const auto prec = static_cast<Precision>(id & kFormatMask);
    const std::size_t expected = t->elements * element_size(prec);
    if (size != expected) {
      errors.count(DecodeError::bad_length, "MTData2: " + std::string(t->name) + " (" + hex4(id) +
                                                ", " + std::string(to_string(prec)) + ") has " +
                                                std::to_string(size) + " bytes, expected " +
                                                std::to_string(expected));
      return false;
    }
    if (t->earth_framed) {
      const auto f = frame_from_bits(id);
      if (!f) {
        errors.count(DecodeError::unsupported,
                     "MTData2: data id " + hex4(id) + " has invalid frame bits 0xc");
        return false;
      }
      if (frame && *frame != *f) {
        errors.count(DecodeError::unsupported,
                     "MTData2: data id " + hex4(id) +
                         " uses a different earth frame than an earlier item in the message");
        return false;
      }
      frame = f;
    }
    double v[9] = {};
    const std::size_t es = element_size(prec);
    for (std::size_t i = 0; i < t->elements; ++i) {
      if (!read_element(d + i * es, prec, v[i])) {
        errors.count(DecodeError::non_finite, "MTData2: " + std::string(t->name) + " element " +
                                                  std::to_string(i) + " is NaN or infinite");
        return false;
      }
    }
    const Eigen::Vector3d v3(v[0], v[1], v[2]);
    switch (t->type) {
      case DataType::quaternion:
      case DataType::delta_q: {
        Eigen::Quaterniond q;
        if (!unit_quaternion(v, q)) {
          errors.count(DecodeError::out_of_range,
                       "MTData2: " + std::string(t->name) + " norm " +
                           std::to_string(Eigen::Vector4d(v[0], v[1], v[2], v[3]).norm()) +
                           ", expected 1");
          return false;
        }
        (t->type == DataType::quaternion ? q_quat : s.delta_q) = q;
        break;
      }
      case DataType::rotation_matrix: {
        Eigen::Matrix3d m;
        for (int c = 0; c < 3; ++c) {
          for (int r = 0; r < 3; ++r) m(r, c) = v[c * 3 + r];
        }
        const double err = (m.transpose() * m - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
        if (!(err <= kUnitTolerance) || m.determinant() <= 0.0) {
          errors.count(DecodeError::out_of_range,
                       "MTData2: rotation matrix is not a rotation (|RᵀR − I| = " +
                           std::to_string(err) + ", det " + std::to_string(m.determinant()) + ")");
          return false;
        }
        q_matrix = Eigen::Quaterniond(m).normalized();
        break;
      }
      case DataType::euler: q_euler = euler_to_quaternion(v[0], v[1], v[2]); break;
      case DataType::delta_v: s.delta_v = v3; break;
      case DataType::acceleration: s.accel = v3; break;
      case DataType::free_acceleration: s.free_accel = v3; break;
      case DataType::rate_of_turn: s.gyro = v3; break;
      case DataType::magnetic_field:
        s.mag = v3;
        s.mag_unit = MagUnit::normalized;
        break;
      default: break;
    }
  }

  if (q_quat) {
    s.orientation = q_quat;
  } else if (q_matrix) {
    s.orientation = q_matrix;
  } else if (q_euler) {
    s.orientation = q_euler;
  }
  if (frame) s.frame = *frame;
  // SampleTimeCoarse carries whole seconds; with it, SampleTimeFine only
  // contributes its sub-second part, which extends the 5-day wrap of the
  // fine counter. Without it, device time is the fine counter alone.
  if (coarse && fine) {
    s.device_ns = static_cast<std::int64_t>(*coarse) * 1'000'000'000 +
                  static_cast<std::int64_t>(*fine % 10'000U) * kFineTickNs;
  } else if (fine) {
    s.device_ns = static_cast<std::int64_t>(*fine) * kFineTickNs;
  } else if (coarse) {
    s.device_ns = static_cast<std::int64_t>(*coarse) * 1'000'000'000;
  }
  s.device_id = std::move(out.device_id);
  s.sensor = out.sensor;
  s.host_ns = out.host_ns;
  out = std::move(s);
  return true;
}

std::string encode_mtdata2(const ImuSample& sample, const OutputConfiguration& config,
                           std::vector<std::uint8_t>& out) {
  const std::size_t start = out.size();
  const auto fail = [&](const OutputItem& item, std::string_view why) {
    out.resize(start);
    return "MTData2 encode: " + std::string(to_string(item.type)) + " (" +
           std::string(to_string(item.precision)) + "): " + std::string(why);
  };
  for (const auto& item : config.items) {
    const std::uint16_t id = item.data_id();
    std::uint32_t integer = 0;
    double v[9];
    std::size_t n = 0;
    switch (item.type) {
      case DataType::packet_counter:
        if (!sample.counter) continue;
        integer = *sample.counter & 0xFFFFU;
        break;
      case DataType::sample_time_fine:
      case DataType::sample_time_coarse: {
        if (!sample.device_ns) continue;
        if (*sample.device_ns < 0) return fail(item, "negative device time");
        const std::int64_t ns = *sample.device_ns;
        integer = item.type == DataType::sample_time_fine
                      ? static_cast<std::uint32_t>(static_cast<std::uint64_t>(ns / kFineTickNs))
                      : static_cast<std::uint32_t>(static_cast<std::uint64_t>(ns / 1'000'000'000));
        break;
      }
      case DataType::status_word: integer = sample.status.raw; break;
      case DataType::status_byte: integer = sample.status.raw & 0xFFU; break;
      case DataType::quaternion:
      case DataType::rotation_matrix:
      case DataType::euler: {
        if (!sample.orientation) continue;
        const Eigen::Matrix3d to_frame = frame_change(sample.frame, item.frame);
        const Eigen::Quaterniond q =
            (Eigen::Quaterniond(to_frame) * *sample.orientation).normalized();
        if (item.type == DataType::quaternion) {
          v[0] = q.w();
          v[1] = q.x();
          v[2] = q.y();
          v[3] = q.z();
          n = 4;
        } else if (item.type == DataType::rotation_matrix) {
          const Eigen::Matrix3d m = q.toRotationMatrix();
          for (int c = 0; c < 3; ++c) {
            for (int r = 0; r < 3; ++r) v[c * 3 + r] = m(r, c);
          }
          n = 9;
        } else {
          const Eigen::Vector3d e = quaternion_to_euler_deg(q);
          v[0] = e.x();
          v[1] = e.y();
          v[2] = e.z();
          n = 3;
        }
        break;
      }
      case DataType::delta_q:
        if (!sample.delta_q) continue;
        v[0] = sample.delta_q->w();
        v[1] = sample.delta_q->x();
        v[2] = sample.delta_q->y();
        v[3] = sample.delta_q->z();
        n = 4;
        break;
      case DataType::free_acceleration: {
        if (!sample.free_accel) continue;
        const Eigen::Vector3d a = frame_change(sample.frame, item.frame) * *sample.free_accel;
        v[0] = a.x();
        v[1] = a.y();
        v[2] = a.z();
        n = 3;
        break;
      }
      case DataType::delta_v:
      case DataType::acceleration:
      case DataType::rate_of_turn:
      case DataType::magnetic_field: {
        const std::optional<Eigen::Vector3d>& f =
            item.type == DataType::delta_v        ? sample.delta_v
            : item.type == DataType::acceleration ? sample.accel
            : item.type == DataType::rate_of_turn ? sample.gyro
                                                  : sample.mag;
        if (!f) continue;
        v[0] = f->x();
        v[1] = f->y();
        v[2] = f->z();
        n = 3;
        break;
      }
    }
    store_be16(id, out);
    if (n == 0) {
      const std::size_t size = info(item.type).int_size;
      out.push_back(static_cast<std::uint8_t>(size));
      if (size == 1) {
        out.push_back(static_cast<std::uint8_t>(integer));
      } else if (size == 2) {
        store_be16(static_cast<std::uint16_t>(integer), out);
      } else {
        store_be32(integer, out);
      }
      continue;
    }
    out.push_back(static_cast<std::uint8_t>(n * element_size(item.precision)));
    for (std::size_t i = 0; i < n; ++i) {
      if (!write_element(v[i], item.precision, out)) {
        return fail(item, "element " + std::to_string(i) + " = " + std::to_string(v[i]) +
                              " is not finite or outside the format's range");
      }
    }
  }
  return {};
}

}  // namespace demtrack::xbus
