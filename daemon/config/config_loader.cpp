#include "daemon/config/config_loader.hpp"

#include <arpa/inet.h>
#include <sys/un.h>

#include <filesystem>

#include "daemon/config/config_sections.hpp"
#include "devices/text_file.hpp"

namespace demtrack::daemon {

namespace config_detail {

std::string Context::resolve(const std::string& path) const {
  const std::filesystem::path p(path);
  if (p.is_absolute() || base_dir.empty()) return path;
  return (std::filesystem::path(base_dir) / p).lexically_normal().string();
}

void Context::check_socket_path(const toml::table& t, const std::string& table_path,
                                std::string_view key, const std::string& resolved) {
  constexpr std::size_t kMax = sizeof(sockaddr_un::sun_path) - 1;  // room for the NUL
  if (resolved.size() <= kMax) return;
  check.error(ConfigChecker::where(t, key), ConfigChecker::dotted(table_path, key),
              "expected a Unix socket path of at most " + std::to_string(kMax) +
                  " bytes (sun_path), found " + std::to_string(resolved.size()) + " bytes");
}

}  // namespace config_detail

namespace {

using config_detail::Context;

void parse_replay(Context& c, const toml::table* t, DaemonConfig& out) {
  const bool needed = out.source == SourceKind::replay;
  if (t == nullptr) {
    if (needed)
      c.check.file_error("replay",
                         "missing; source kind \"replay\" needs a [replay] table with file");
    return;
  }
  c.check.allow_keys(*t, "replay", {"file", "speed", "loop"});
  if (const auto f = c.check.string(*t, "replay", "file", needed)) out.replay.file = c.resolve(*f);
  if (const auto s = c.check.number(*t, "replay", "speed", false, 0, 1000)) out.replay.speed = *s;
  if (const auto l = c.check.boolean(*t, "replay", "loop", false)) out.replay.loop = *l;
}

void parse_user(Context& c, const toml::table& t, DaemonConfig& out) {
  c.check.allow_keys(t, "user", {"name", "calibration", "body"});
  if (const auto n = c.check.non_empty_string(t, "user", "name", false, "a user name"))
    out.user.name = *n;
  if (const auto f = c.check.string(t, "user", "calibration", false))
    out.user.calibration_file = c.resolve(*f);
  const toml::table* b = c.check.table(t, "user", "body");
  if (b == nullptr) return;
  c.check.allow_keys(
      *b, "user.body",
      {"height", "shoulder_width", "upper_arm", "forearm", "hand_length", "hand_breadth"});
  auto& m = out.user.body;
  const std::size_t before = c.check.errors().size();
  // Coarse bounds here (m); skel::validate() applies the anatomical ranges.
  if (const auto v = c.check.number(*b, "user.body", "height", false, 0.5, 2.5)) m.height = *v;
  const auto opt = [&](std::string_view key, std::optional<double>& field) {
    if (const auto v = c.check.number(*b, "user.body", key, false, 0.01, 1.5)) field = *v;
  };
  opt("shoulder_width", m.shoulder_width);
  opt("upper_arm", m.upper_arm);
  opt("forearm", m.forearm);
  opt("hand_length", m.hand_length);
  opt("hand_breadth", m.hand_breadth);
  if (c.check.errors().size() == before) {
    if (const auto why = skel::validate(m)) c.check.error(b->source(), "user.body", *why);
  }
}

void parse_fusion(Context& c, const toml::table& t, DaemonConfig& out) {
  c.check.allow_keys(t, "fusion",
                     {"output_rate_hz", "output_delay_ms", "hold_ms", "decay_ms", "joint_limits",
                      "joint_heading"});
  auto& f = out.fusion;
  if (const auto r = c.check.number(t, "fusion", "output_rate_hz", false, 1, 1000))
    f.output_rate_hz = *r;
  if (const auto d = c.check.number(t, "fusion", "output_delay_ms", false, 0, 1000))
    f.output_delay_ns = static_cast<std::int64_t>(std::llround(*d * 1e6));
  if (const auto h = c.check.number(t, "fusion", "hold_ms", false, 0, 60000))
    f.degrade.hold_ns = static_cast<std::int64_t>(*h * 1e6);
  if (const auto d = c.check.number(t, "fusion", "decay_ms", false, 0, 60000))
    f.degrade.decay_ns = static_cast<std::int64_t>(*d * 1e6);
  if (const auto j = c.check.boolean(t, "fusion", "joint_limits", false)) f.joint_limits = *j;
  if (const auto j = c.check.boolean(t, "fusion", "joint_heading", false)) f.joint_heading = *j;
}

void parse_recording(Context& c, const toml::table& t, DaemonConfig& out) {
  c.check.allow_keys(t, "recording",
                     {"enabled", "path", "compression", "record_samples", "record_frames"});
  auto& r = out.recording;
  if (const auto e = c.check.boolean(t, "recording", "enabled", false)) r.enabled = *e;
  if (const auto p =
          c.check.non_empty_string(t, "recording", "path", r.enabled, "a file or folder path"))
    r.path = c.resolve(*p);
  if (const auto z = c.check.choice(t, "recording", "compression", false, {"none", "zstd", "lz4"}))
    r.compression = *z;
  if (const auto s = c.check.boolean(t, "recording", "record_samples", false))
    r.record_samples = *s;
  if (const auto f = c.check.boolean(t, "recording", "record_frames", false)) r.record_frames = *f;
}

void parse_status(Context& c, const toml::table& t, DaemonConfig& out) {
  c.check.allow_keys(t, "status", {"socket", "terminal", "rate_hz"});
  if (const auto s = c.check.string(t, "status", "socket", false)) {
    out.status.socket_path = s->empty() ? "" : c.resolve(*s);
    c.check_socket_path(t, "status", "socket", out.status.socket_path);
  }
  if (const auto v = c.check.boolean(t, "status", "terminal", false)) out.status.terminal = *v;
  if (const auto r = c.check.number(t, "status", "rate_hz", false, 0.5, 60))
    out.status.terminal_rate_hz = *r;
}

// [view]: the live page. The address must be numeric (what civetweb
// binds); anything but loopback is the operator's explicit choice.
void parse_view(Context& c, const toml::table& t, DaemonConfig& out) {
  c.check.allow_keys(t, "view", {"enabled", "address", "port"});
  if (const auto e = c.check.boolean(t, "view", "enabled", false)) out.view.enabled = *e;
  if (const auto a =
          c.check.non_empty_string(t, "view", "address", false, "a numeric IPv4 address")) {
    in_addr parsed{};
    if (::inet_pton(AF_INET, a->c_str(), &parsed) != 1) {
      c.check.error(ConfigChecker::where(t, "address"), "view.address",
                    "expected a numeric IPv4 address such as \"127.0.0.1\" (loopback) or "
                    "\"0.0.0.0\" (every interface), found \"" +
                        *a + "\"");
    } else {
      out.view.address = *a;
    }
  }
  // 0: any free port (the log and scripts/run say which).
  if (const auto p = c.check.integer(t, "view", "port", false, 0, 65535))
    out.view.port = static_cast<std::uint16_t>(*p);
}

}  // namespace

std::string_view to_string(SourceKind k) {
  switch (k) {
    case SourceKind::simulated: return "simulated";
    case SourceKind::live: return "live";
    case SourceKind::replay: return "replay";
  }
  return "?";
}

ConfigLoadResult parse_config(std::string_view text, const std::string& file) {
  ConfigChecker check(file);
  const auto parsed = check.parse(text);
  if (!parsed) return {std::nullopt, check.take_sorted_errors()};
  const toml::table& root = *parsed;
  DaemonConfig out;
  out.file = file;
  check.allow_keys(root, "",
                   {"source", "simulation", "device", "replay", "user", "fusion", "output",
                    "recording", "status", "view"});
  const std::string base = std::filesystem::path(file).parent_path().string();

  // [source] first: profile_dirs decide which profiles the devices may name.
  if (const toml::table* s = check.table(root, "", "source")) {
    check.allow_keys(*s, "source", {"kind", "profile_dirs"});
    if (const auto k = check.choice(*s, "source", "kind", false, {"simulated", "live", "replay"})) {
      out.source = *k == "live"     ? SourceKind::live
                   : *k == "replay" ? SourceKind::replay
                                    : SourceKind::simulated;
    }
    if (const auto dirs = check.strings(*s, "source", "profile_dirs", false)) {
      const ProfileCatalog none;
      const Context paths{check, none, base};
      for (const auto& d : *dirs) out.profile_dirs.push_back(paths.resolve(d));
    }
  }
  const ProfileCatalog catalog = load_profile_catalog(profile_search_dirs(out.profile_dirs));
  Context c{check, catalog, base};

  if (const toml::table* t = check.table(root, "", "simulation")) {
    config_detail::parse_simulation(c, *t, out);
  }
  config_detail::parse_devices(c, root, out);
  if (out.source == SourceKind::live && out.devices.empty() && root.get("device") == nullptr) {
    check.file_error("device", "missing; source kind \"live\" needs at least one [[device]]");
  }
  parse_replay(c, check.table(root, "", "replay"), out);
  if (const toml::table* t = check.table(root, "", "user")) parse_user(c, *t, out);
  out.simulation.trainee.body = out.user.body;  // the simulated trainee has the user's build
  if (const toml::table* t = check.table(root, "", "fusion")) parse_fusion(c, *t, out);
  if (const toml::table* t = check.table(root, "", "output"))
    config_detail::parse_outputs(c, *t, out);
  if (const toml::table* t = check.table(root, "", "recording")) parse_recording(c, *t, out);
  if (const toml::table* t = check.table(root, "", "status")) parse_status(c, *t, out);
  if (const toml::table* t = check.table(root, "", "view")) parse_view(c, *t, out);

  ConfigLoadResult result{std::nullopt, check.take_sorted_errors()};
  if (result.errors.empty()) result.config = std::move(out);
  return result;
}

ConfigLoadResult load_config(const std::string& path) {
  std::string why;
  const auto text = read_text_file(path, kMaxSettingsFileBytes, why);
  if (!text) return ConfigLoadResult{std::nullopt, {unreadable_file_error(path, why)}};
  return parse_config(*text, path);
}

}  // namespace demtrack::daemon
