#include "devices/dbc/mti_can_decoder.hpp"

#include <algorithm>
#include <cmath>

#include "devices/xbus/xbus_mtdata2.hpp"

namespace demtrack {

namespace {

struct Binding {
  MtiCanMessage kind;
  std::string_view message;
  std::array<std::string_view, 4> signals;  // empty = unused
};

constexpr Binding kBindings[kMtiCanMessageCount] = {
    {MtiCanMessage::error, "Error", {"ErrorCode"}},
    {MtiCanMessage::warning, "Warning", {"WarningCode"}},
    {MtiCanMessage::sample_time, "SampleTime", {"SampleTimeUs"}},
    {MtiCanMessage::group_counter, "GroupCounter", {"GroupCounter"}},
    {MtiCanMessage::status_word, "StatusWord", {"StatusWord"}},
    {MtiCanMessage::quaternion, "Quaternion", {"QuatW", "QuatX", "QuatY", "QuatZ"}},
    {MtiCanMessage::delta_q, "DeltaQ", {"DeltaQW", "DeltaQX", "DeltaQY", "DeltaQZ"}},
    {MtiCanMessage::rate_of_turn, "RateOfTurn", {"GyrX", "GyrY", "GyrZ"}},
    {MtiCanMessage::delta_v, "DeltaV", {"DeltaVX", "DeltaVY", "DeltaVZ", "DeltaVExponent"}},
    {MtiCanMessage::acceleration, "Acceleration", {"AccX", "AccY", "AccZ"}},
    {MtiCanMessage::free_acceleration, "FreeAcceleration", {"FreeAccX", "FreeAccY", "FreeAccZ"}},
    {MtiCanMessage::magnetic_field, "MagneticField", {"MagX", "MagY", "MagZ"}},
};

const Binding& binding(MtiCanMessage m) { return kBindings[static_cast<std::size_t>(m)]; }

// A decoded quaternion is a 16-bit quantisation; anything further from
// unit norm than a few quanta (plus the 2^-15 vs 1/32767 scale question)
// is corrupt.
constexpr double kQuaternionTolerance = 0.01;

bool to_unit(const std::array<double, 4>& v, Eigen::Quaterniond& q) {
  q = Eigen::Quaterniond(v[0], v[1], v[2], v[3]);
  const double n = q.norm();
  if (!(std::abs(n - 1.0) <= kQuaternionTolerance)) return false;
  q.coeffs() /= n;
  return true;
}

}  // namespace

std::string_view dbc_name(MtiCanMessage m) { return binding(m).message; }

std::optional<MtiCanMessage> mti_can_message_from_name(std::string_view name) {
  for (const auto& b : kBindings) {
    if (b.message == name) return b.kind;
  }
  return std::nullopt;
}

std::optional<MtiCanLayout> MtiCanLayout::bind(std::shared_ptr<const dbc::Database> db,
                                               std::string& error) {
  MtiCanLayout l;
  for (const auto& b : kBindings) {
    const dbc::Message* m = db->find(b.message);
    if (m == nullptr) continue;
    // Signals are matched by position so the decoder can index values
    // directly; the DBC must list them in this order.
    std::size_t n = 0;
    for (const auto& s : b.signals) n += s.empty() ? 0 : 1;
    if (m->signals.size() != n) {
      error = "DBC message '" + m->name + "' has " + std::to_string(m->signals.size()) +
              " signals, mti-can expects " + std::to_string(n);
      return std::nullopt;
    }
    for (std::size_t i = 0; i < n; ++i) {
      if (m->signals[i].name != b.signals[i] || m->signals[i].multiplexer >= 0) {
        error = "DBC message '" + m->name + "' signal " + std::to_string(i) + " is '" +
                m->signals[i].name + "', mti-can expects a plain signal '" +
                std::string(b.signals[i]) + "'";
        return std::nullopt;
      }
    }
    l.messages_[static_cast<std::size_t>(b.kind)] = m;
  }
  l.codec_ = std::make_shared<const dbc::Codec>(*db);
  l.db_ = std::move(db);
  return l;
}

std::optional<MtiCanMessage> MtiCanLayout::kind(const dbc::Message* m) const {
  for (std::size_t i = 0; i < kMtiCanMessageCount; ++i) {
    if (messages_[i] == m && m != nullptr) return static_cast<MtiCanMessage>(i);
  }
  return std::nullopt;
}

MtiCanDecoder::MtiCanDecoder(MtiCanLayout layout, MtiCanOptions options)
    : layout_(std::move(layout)), options_(std::move(options)) {
  for (const auto m : options_.group) complete_mask_ |= 1U << static_cast<unsigned>(m);
}

void MtiCanDecoder::begin_group(const Packet& p) {
  pending_ = ImuSample{};
  pending_.device_id = p.device_id;
  pending_.host_ns = p.t_ns;
  pending_.sensor = options_.sensor;
  present_ = 0;
  has_pending_ = true;
}

void MtiCanDecoder::emit(SampleSink& sink) {
  if (has_pending_ && present_ != 0) sink.on_imu(pending_);
  has_pending_ = false;
  present_ = 0;
}

void MtiCanDecoder::flush(SampleSink& sink) { emit(sink); }

void MtiCanDecoder::decode(const Packet& packet, SampleSink& sink) {
  if (packet.kind == PacketKind::can_error) {
    errors_.count(DecodeError::unsupported, "CAN error frame (bus error, not MTi data)");
    return;
  }
  if (packet.kind != PacketKind::can && packet.kind != PacketKind::can_fd) {
    errors_.count(DecodeError::unsupported, "mti-can decodes CAN frames only");
    return;
  }
  if (!layout_.codec().decode(packet.can_id, packet.bytes, values_, errors_)) return;
  const dbc::Message* m = layout_.codec().message(packet.can_id);
  const auto kind = layout_.kind(m);
  if (!kind) {
    ++ignored_;
    return;
  }
  const auto v = [&](std::size_t i) { return values_[i].value; };
  const unsigned bit = 1U << static_cast<unsigned>(*kind);
  switch (*kind) {
    case MtiCanMessage::error:
      last_device_error_ = static_cast<std::uint8_t>(values_[0].raw);
      errors_.count(DecodeError::device_error,
                    "MTi CAN error code " + std::to_string(values_[0].raw) +
                        (values_[0].raw == 1 ? " (output buffer overflow)" : ""));
      return;
    case MtiCanMessage::warning: ++warnings_; return;
    case MtiCanMessage::sample_time: {
      const std::int64_t t = static_cast<std::int64_t>(values_[0].raw) * 1000;
      if (has_pending_ && pending_.device_ns == t) return;  // same group
      emit(sink);
      begin_group(packet);
      pending_.device_ns = t;
      present_ |= bit;
      break;
    }
    default: {
      if (!has_pending_ || (present_ & bit) != 0) {
        emit(sink);
        begin_group(packet);
      }
      // Validate before touching the pending sample, so a corrupt frame
      // leaves the group as it was.
      Eigen::Quaterniond q;
      if (*kind == MtiCanMessage::quaternion || *kind == MtiCanMessage::delta_q) {
        if (!to_unit({v(0), v(1), v(2), v(3)}, q)) {
          errors_.count(DecodeError::out_of_range,
                        "MTi CAN " + std::string(dbc_name(*kind)) + " norm " +
                            std::to_string(Eigen::Vector4d(v(0), v(1), v(2), v(3)).norm()) +
                            ", expected 1");
          return;
        }
      }
      switch (*kind) {
        case MtiCanMessage::group_counter:
          pending_.counter = static_cast<std::uint32_t>(values_[0].raw);
          break;
        case MtiCanMessage::status_word:
          pending_.status = xbus::status_from_word(static_cast<std::uint32_t>(values_[0].raw));
          break;
        case MtiCanMessage::quaternion: pending_.orientation = q; break;
        case MtiCanMessage::delta_q: pending_.delta_q = q; break;
        case MtiCanMessage::rate_of_turn: pending_.gyro = Eigen::Vector3d(v(0), v(1), v(2)); break;
        case MtiCanMessage::delta_v: {
          const int e = static_cast<int>(values_[3].raw);
          pending_.delta_v =
              Eigen::Vector3d(std::ldexp(v(0), -e), std::ldexp(v(1), -e), std::ldexp(v(2), -e));
          break;
        }
        case MtiCanMessage::acceleration: pending_.accel = Eigen::Vector3d(v(0), v(1), v(2)); break;
        case MtiCanMessage::free_acceleration:
          pending_.free_accel = Eigen::Vector3d(v(0), v(1), v(2));
          break;
        case MtiCanMessage::magnetic_field:
          pending_.mag = Eigen::Vector3d(v(0), v(1), v(2));
          pending_.mag_unit = MagUnit::normalized;
          break;
        default: break;
      }
      present_ |= bit;
      break;
    }
  }
  if (complete_mask_ != 0 && (present_ & complete_mask_) == complete_mask_) emit(sink);
}

MtiCanEncoder::MtiCanEncoder(MtiCanLayout layout, std::vector<MtiCanMessage> outputs)
    : layout_(std::move(layout)), outputs_(std::move(outputs)) {
  if (outputs_.empty()) {
    outputs_ = {MtiCanMessage::sample_time,       MtiCanMessage::group_counter,
                MtiCanMessage::status_word,       MtiCanMessage::quaternion,
                MtiCanMessage::delta_q,           MtiCanMessage::rate_of_turn,
                MtiCanMessage::delta_v,           MtiCanMessage::acceleration,
                MtiCanMessage::free_acceleration, MtiCanMessage::magnetic_field};
  }
}

std::string MtiCanEncoder::encode(const ImuSample& s, std::vector<Packet>& out) const {
  constexpr MtiCanMessage kOrder[] = {
      MtiCanMessage::sample_time,   MtiCanMessage::group_counter, MtiCanMessage::status_word,
      MtiCanMessage::quaternion,    MtiCanMessage::delta_q,       MtiCanMessage::rate_of_turn,
      MtiCanMessage::delta_v,       MtiCanMessage::acceleration,  MtiCanMessage::free_acceleration,
      MtiCanMessage::magnetic_field};
  const std::size_t start = out.size();
  for (const auto kind : kOrder) {
    if (std::find(outputs_.begin(), outputs_.end(), kind) == outputs_.end()) continue;
    const dbc::Message* m = layout_.message(kind);
    if (m == nullptr) continue;
    const auto& names = binding(kind).signals;
    std::array<dbc::NamedValue, 4> values;
    std::size_t n = 0;
    const auto put3 = [&](const Eigen::Vector3d& x) {
      values = {dbc::NamedValue{names[0], x.x()}, {names[1], x.y()}, {names[2], x.z()}, {}};
      n = 3;
    };
    // The largest int16 quaternion component at scale 2^-15 is 32767/32768.
    const auto put_q = [&](const Eigen::Quaterniond& q) {
      const double lim = 32767.0 * m->signals[0].factor;
      const Eigen::Quaterniond u = q.normalized();
      values = {dbc::NamedValue{names[0], std::clamp(u.w(), -1.0, lim)},
                {names[1], std::clamp(u.x(), -1.0, lim)},
                {names[2], std::clamp(u.y(), -1.0, lim)},
                {names[3], std::clamp(u.z(), -1.0, lim)}};
      n = 4;
    };
    switch (kind) {
      case MtiCanMessage::sample_time:
        if (!s.device_ns || *s.device_ns < 0) continue;
        values[0] = {names[0], static_cast<double>(static_cast<std::uint32_t>(
                                   static_cast<std::uint64_t>(*s.device_ns / 1000)))};
        n = 1;
        break;
      case MtiCanMessage::group_counter:
        if (!s.counter) continue;
        values[0] = {names[0], static_cast<double>(*s.counter & 0xFFFFU)};
        n = 1;
        break;
      case MtiCanMessage::status_word:
        values[0] = {names[0], static_cast<double>(s.status.raw)};
        n = 1;
        break;
      case MtiCanMessage::quaternion:
        if (!s.orientation) continue;
        put_q(*s.orientation);
        break;
      case MtiCanMessage::delta_q:
        if (!s.delta_q) continue;
        put_q(*s.delta_q);
        break;
      case MtiCanMessage::rate_of_turn:
        if (!s.gyro) continue;
        put3(*s.gyro);
        break;
      case MtiCanMessage::acceleration:
        if (!s.accel) continue;
        put3(*s.accel);
        break;
      case MtiCanMessage::free_acceleration:
        if (!s.free_accel) continue;
        put3(*s.free_accel);
        break;
      case MtiCanMessage::magnetic_field:
        if (!s.mag) continue;
        put3(*s.mag);
        break;
      case MtiCanMessage::delta_v: {
        if (!s.delta_v) continue;
        // The largest exponent that keeps every mantissa within int16
        // gives the finest resolution.
        const double peak = s.delta_v->cwiseAbs().maxCoeff();
        if (!std::isfinite(peak)) {
          out.resize(start);
          return "mti-can encode DeltaV: NaN or infinite";
        }
        int e = 30;
        while (e > 0 && std::ldexp(peak, e) > 32767.0) --e;
        if (std::ldexp(peak, e) > 32767.0) {
          out.resize(start);
          return "DeltaV " + std::to_string(peak) + " m/s exceeds the int16 mantissa at exponent 0";
        }
        const Eigen::Vector3d mant = *s.delta_v * std::ldexp(1.0, e);
        values = {dbc::NamedValue{names[0], std::nearbyint(mant.x())},
                  {names[1], std::nearbyint(mant.y())},
                  {names[2], std::nearbyint(mant.z())},
                  {names[3], static_cast<double>(e)}};
        n = 4;
        break;
      }
      default: continue;
    }
    Packet p;
    p.device_id = s.device_id;
    p.transport = Transport::can;
    p.kind = PacketKind::can;
    p.t_ns = s.host_ns;
    p.can_id = m->can_id();
    const std::string why =
        layout_.codec().encode(*m, std::span<const dbc::NamedValue>(values.data(), n), p.bytes);
    if (!why.empty()) {
      out.resize(start);
      return "mti-can encode " + m->name + ": " + why;
    }
    out.push_back(std::move(p));
  }
  return {};
}

}  // namespace demtrack
