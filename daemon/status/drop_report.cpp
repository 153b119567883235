#include "daemon/status/drop_report.hpp"

namespace demtrack::daemon {

DropReport::Totals DropReport::totals_of(const StationStatus& s) {
  Totals t;
  t.queue_full = s.packet_queue_dropped;
  for (const auto& d : s.devices) t.transport += d.drops_transport;
  t.late = s.late_packets;
  t.stale = s.stale_frames;
  for (const auto& o : s.outputs) {
    if (o.dropped == 0 && o.stale == 0) continue;  // only outputs that lost something
    OutputTotals& ot = t.outputs[o.name];
    ot.queue_full += o.dropped;
    ot.stale += o.stale;
  }
  return t;
}

std::optional<std::string> DropReport::line(std::int64_t now_ns, const StationStatus& s,
                                            std::int64_t max_age_ns) {
  Totals t = totals_of(s);
  if (t == reported_) return std::nullopt;
  if (any_line_ && now_ns < next_ns_) return std::nullopt;
  // Counters only grow, except an output's after a reload replaced it:
  // a count below the last one reported starts from zero again.
  const auto since = [](std::uint64_t now, std::uint64_t before) {
    return now >= before ? now - before : now;
  };
  const Totals& r = reported_;
  std::string text =
      "dropped since the last report: " + std::to_string(since(t.queue_full, r.queue_full)) +
      " packets (packet queue full, of " + std::to_string(s.packet_queue_capacity) + "), " +
      std::to_string(since(t.transport, r.transport)) + " packets (device read queues full), " +
      std::to_string(since(t.late, r.late)) + " late packets, " +
      std::to_string(since(t.stale, r.stale)) + " stale frames (" +
      (max_age_ns > 0 ? "older than " + std::to_string(max_age_ns / 1'000'000) + " ms, not sent"
                      : std::string("no maximum age")) +
      ")";
  std::string outputs;
  for (const auto& [name, o] : t.outputs) {
    const auto old = r.outputs.find(name);
    const OutputTotals before = old == r.outputs.end() ? OutputTotals{} : old->second;
    if (o == before) continue;
    outputs += (outputs.empty() ? "" : ", ") + name + " " +
               std::to_string(since(o.queue_full, before.queue_full)) + " (queue full) " +
               std::to_string(since(o.stale, before.stale)) + " (stale)";
  }
  text += "; outputs: ";
  text += outputs.empty() ? std::string("none") : outputs;
  std::string per_device;
  for (const auto& d : s.devices) {
    if (d.drops > 0)
      per_device += (per_device.empty() ? "" : ", ") + d.slot + " " + std::to_string(d.drops);
  }
  text += "; totals per device: ";
  text += per_device.empty() ? std::string("none") : per_device;
  reported_ = std::move(t);
  next_ns_ = now_ns + period_ns_;
  any_line_ = true;
  return text;
}

}  // namespace demtrack::daemon
