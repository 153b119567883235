// Pipeline (devices/pipeline/pipeline.hpp): slots, decoders, the output clock and
// the fuser wired together.
#include "devices/pipeline/pipeline.hpp"

#include <cmath>
#include <unordered_map>
#include <utility>

#include "devices/dbc/mti_can_decoder.hpp"
#include "devices/pipeline/pipeline_clock.hpp"
#include "devices/pipeline/pipeline_config.hpp"

namespace demtrack {

namespace {

// Per slot: the attached device's decoder and how much of its error
// counters the slot status has already taken over.
struct SlotDecoder {
  std::unique_ptr<Decoder> decoder;
  std::array<std::uint64_t, kDecodeErrorCount> mirrored{};
  std::uint64_t mirrored_total = 0;
};

}  // namespace

struct Pipeline::Impl : SampleSink {
  Impl(PipelineConfig c, fusion::FuserConfig fc)
      : config(std::move(c)), fuser(std::move(fc)), clock(config.output_period_ns) {
    if (config.body_calibration) fuser.set_body_calibration(*config.body_calibration);
    for (const PipelineDevice& d : config.devices) {
      PipelineDeviceStatus s;
      s.slot = d.slot;
      s.codec = d.profile.codec;
      status.push_back(std::move(s));
    }
    slots.resize(config.devices.size());
  }

  // SampleSink: decoded samples of slot `current`, renamed to the slot so
  // the fuser's bindings (keyed by slot) find them whatever device it is.
  void on_imu(const ImuSample& s) override {
    imu = s;
    imu.device_id = config.devices[current].slot;
    ++status[current].samples;
    fuser.push(imu);
    if (observer != nullptr) observer->on_imu(imu);
  }
  void on_glove(const GloveSample& s) override {
    glove = s;
    glove.device_id = config.devices[current].slot;
    ++status[current].samples;
    fuser.push(glove);
    if (observer != nullptr) observer->on_glove(glove);
  }

  std::optional<std::size_t> slot_index(std::string_view name) const {
    for (std::size_t i = 0; i < config.devices.size(); ++i) {
      if (config.devices[i].slot == name) return i;
    }
    return std::nullopt;
  }

  // Takes the decoder's new errors into the slot status, so the status
  // keeps counting across decoders (re-plugs). Only the last message
  // survives in DecodeErrors, so earlier kinds are counted without one.
  void mirror_errors(std::size_t i) {
    SlotDecoder& sd = slots[i];
    const DecodeErrors& e = sd.decoder->errors();
    if (e.total() == sd.mirrored_total) return;
    DecodeErrors& out = status[i].errors;
    for (std::size_t k = 0; k < kDecodeErrorCount; ++k) {
      const auto kind = static_cast<DecodeError>(k);
      if (kind == e.last_kind()) continue;
      for (std::uint64_t n = sd.mirrored[k]; n < e[kind]; ++n) out.count(kind, {});
      sd.mirrored[k] = e[kind];
    }
    const auto last = static_cast<std::size_t>(e.last_kind());
    for (std::uint64_t n = sd.mirrored[last]; n < e[e.last_kind()]; ++n) {
      out.count(e.last_kind(), e.last_message());
    }
    sd.mirrored[last] = e[e.last_kind()];
    sd.mirrored_total = e.total();
  }

  void detach_slot(std::size_t i) {
    SlotDecoder& sd = slots[i];
    if (sd.decoder) {
      // A CAN MTi's pending group is complete data: hand it on before the
      // decoder goes (MtiCanDecoder::flush, "device stop").
      if (auto* can = dynamic_cast<MtiCanDecoder*>(sd.decoder.get())) {
        current = i;
        can->flush(*this);
      }
      mirror_errors(i);
    }
    if (!status[i].device_id.empty()) attached.erase(status[i].device_id);
    sd = SlotDecoder{};
    status[i].attached = false;
    status[i].device_id.clear();
  }

  // The first tick is the first multiple at or after the first time seen,
  // not that time less the output delay: no frame before any data.
  void start_clock(std::int64_t t_ns) {
    if (!clock.pending_tick() && !clock.last_tick()) (void)clock.next_before(t_ns);
  }

  void emit(std::int64_t t, const FrameCallback& on_frame) {
    if (calibration && calibration->status() == fusion::CalibrationStatus::running &&
        t >= calibration->start_ns()) {
      calibration->update(fuser, t);
    }
    ++counters.frames;
    if (receiver) {
      fuser.sample(t, receiver->slot());
      receiver->commit();
      return;
    }
    const fusion::Frame& f = fuser.frame_at(t);
    if (on_frame) on_frame(f);
  }

  PipelineConfig config;
  fusion::Fuser fuser;
  OutputClock clock;
  std::vector<PipelineDeviceStatus> status;
  std::vector<SlotDecoder> slots;
  std::unordered_map<std::string, std::size_t> attached;  // device id → slot
  PipelineCounters counters;
  std::unique_ptr<fusion::CalibrationProcedure> calibration;
  SampleSink* observer = nullptr;
  FrameInputsReceiver* receiver = nullptr;
  std::size_t current = 0;  // slot whose decoder is running
  ImuSample imu;            // scratch for the renamed samples
  GloveSample glove;
};

std::unique_ptr<Pipeline> Pipeline::create(PipelineConfig config, std::string& error) {
  auto fc = build_fuser_config(config, error);
  if (!fc) return nullptr;
  for (const PipelineDevice& d : config.devices) {
    // A HID sensor's descriptor may only be known when the device appears
    // (attach with a descriptor); everything else must be buildable now,
    // so a bad DBC path fails at start, not at the first plug-in.
    if (d.profile.codec == "hid-sensor" && d.report_descriptor.empty()) continue;
    if (!make_decoder(d, error)) return nullptr;
  }
  return std::unique_ptr<Pipeline>(
      new Pipeline(std::make_unique<Impl>(std::move(config), std::move(*fc))));
}

Pipeline::Pipeline(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
Pipeline::~Pipeline() = default;

std::optional<std::string> Pipeline::attach(std::string_view slot, const std::string& device_id) {
  Impl& m = *impl_;
  const auto i = m.slot_index(slot);
  if (!i) return "unknown slot '" + std::string(slot) + "'";
  if (device_id.empty()) return "slot '" + std::string(slot) + "': empty device id";
  std::string error;
  auto decoder = make_decoder(m.config.devices[*i], error);
  if (!decoder) return error;
  if (const auto it = m.attached.find(device_id); it != m.attached.end()) {
    m.detach_slot(it->second);  // moved here from another slot (or re-plugged)
  }
  m.detach_slot(*i);  // whatever device held the slot before
  m.slots[*i].decoder = std::move(decoder);
  m.attached.emplace(device_id, *i);
  m.status[*i].attached = true;
  m.status[*i].device_id = device_id;
  return std::nullopt;
}

std::optional<std::string> Pipeline::attach(std::string_view slot, const std::string& device_id,
                                            std::vector<std::uint8_t> report_descriptor) {
  const auto i = impl_->slot_index(slot);
  if (!i) return "unknown slot '" + std::string(slot) + "'";
  impl_->config.devices[*i].report_descriptor = std::move(report_descriptor);
  return attach(slot, device_id);
}

void Pipeline::detach(const std::string& device_id) {
  const auto it = impl_->attached.find(device_id);
  if (it != impl_->attached.end()) impl_->detach_slot(it->second);
}

void Pipeline::push(const Packet& p, const FrameCallback& on_frame) {
  Impl& m = *impl_;
  ++m.counters.packets;
  m.start_clock(p.t_ns);
  while (const auto t = m.clock.next_before(p.t_ns - m.config.output_delay_ns))
    m.emit(*t, on_frame);
  m.counters.clock_jumps = m.clock.jumps();

  const auto it = m.attached.find(p.device_id);
  if (it == m.attached.end()) {
    ++m.counters.unknown_device_packets;
    return;
  }
  const std::size_t i = it->second;
  PipelineDeviceStatus& st = m.status[i];
  if (const auto last = m.clock.last_tick(); last && p.t_ns <= *last) {
    ++m.counters.late_packets;
    ++st.late_packets;
  }
  ++st.packets;
  st.last_packet_ns = p.t_ns;
  m.current = i;
  m.slots[i].decoder->decode(p, m);
  m.mirror_errors(i);
}

void Pipeline::advance_to(std::int64_t t_ns, const FrameCallback& on_frame) {
  Impl& m = *impl_;
  m.start_clock(t_ns);
  while (const auto t = m.clock.next_through(t_ns - m.config.output_delay_ns)) m.emit(*t, on_frame);
  m.counters.clock_jumps = m.clock.jumps();
}

void Pipeline::start_calibration(fusion::CalibrationPlan plan, std::int64_t t_ns) {
  impl_->calibration = std::make_unique<fusion::CalibrationProcedure>(std::move(plan), t_ns);
}

const fusion::CalibrationProcedure* Pipeline::calibration() const {
  return impl_->calibration.get();
}

void Pipeline::set_sample_observer(SampleSink* observer) { impl_->observer = observer; }

void Pipeline::set_frame_inputs_receiver(FrameInputsReceiver* receiver) {
  impl_->receiver = receiver;
}

fusion::Fuser& Pipeline::fuser() { return impl_->fuser; }
const fusion::Fuser& Pipeline::fuser() const { return impl_->fuser; }
const PipelineConfig& Pipeline::config() const { return impl_->config; }
const std::vector<PipelineDeviceStatus>& Pipeline::devices() const { return impl_->status; }
const PipelineCounters& Pipeline::counters() const { return impl_->counters; }

}  // namespace demtrack
