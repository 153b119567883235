// [[output.vmc]], [[output.dem_stream]], [[output.dds]].
#include <arpa/inet.h>
#include <cctype>

#include <map>
#include <set>
#include <tuple>

#include "daemon/config/config_loader.hpp"
#include "daemon/config/config_sections.hpp"
#include "daemon/outputs/dds/ros2_name.hpp"

namespace demtrack::daemon {

bool is_valid_address(std::string_view address) {
  if (address == "localhost") return true;
  const std::string s(address);
  unsigned char buf[sizeof(struct in6_addr)];
  return inet_pton(AF_INET, s.c_str(), buf) == 1 || inet_pton(AF_INET6, s.c_str(), buf) == 1;
}

namespace config_detail {

namespace {

// UDP destinations already taken, to report two outputs on one address:port.
using Endpoints = std::map<std::pair<std::string, std::uint16_t>, std::string>;

std::optional<std::string> address(Context& c, const toml::table& t, const std::string& path) {
  auto a = c.check.string(t, path, "address", false);
  if (a && !is_valid_address(*a)) {
    c.check.error(t.get("address")->source(), path + ".address",
                  "'" + *a + "' is not an IPv4 or IPv6 address (or \"localhost\")");
    return std::nullopt;
  }
  return a;
}

void claim(Context& c, Endpoints& taken, const toml::table& t, const std::string& path,
           const std::string& addr, std::uint16_t port) {
  // "localhost" and 127.0.0.1 are the same destination for the receiver.
  const std::string key_addr = addr == "localhost" ? "127.0.0.1" : addr;
  const auto [it, fresh] = taken.emplace(std::make_pair(key_addr, port), path);
  if (!fresh) {
    c.check.error(ConfigChecker::where(t, "port"), path + ".port",
                  addr + ":" + std::to_string(port) + " is already used by " + it->second);
  }
}

}  // namespace

void parse_outputs(Context& c, const toml::table& t, DaemonConfig& out) {
  c.check.allow_keys(t, "output", {"max_age_ms", "vmc", "dem_stream", "dds"});
  if (const auto a = c.check.number(t, "output", "max_age_ms", false, 0, 60000))
    out.output_max_age_ns = static_cast<std::int64_t>(*a * 1e6);
  Endpoints taken;
  const auto vmcs = c.check.tables(t, "output", "vmc");
  for (std::size_t i = 0; i < vmcs.size(); ++i) {
    if (vmcs[i] == nullptr) continue;
    const toml::table& v = *vmcs[i];
    const std::string path = ConfigChecker::indexed("output.vmc", i);
    c.check.allow_keys(v, path, {"mode", "address", "port", "rate_hz"});
    VmcOptions o;
    if (const auto m = c.check.choice(v, path, "mode", false, {"performer", "assistant"})) {
      o.mode = *m == "assistant" ? VmcOptions::Mode::assistant : VmcOptions::Mode::performer;
    }
    // The VMC conventions: a Performer listens on 39539, an Assistant on 39540.
    o.port = o.mode == VmcOptions::Mode::assistant ? 39540 : 39539;
    if (const auto a = address(c, v, path)) o.address = *a;
    if (const auto p = c.check.integer(v, path, "port", false, 1, 65535))
      o.port = static_cast<std::uint16_t>(*p);
    if (const auto r = c.check.number(v, path, "rate_hz", false, 1, 1000)) o.rate_hz = *r;
    claim(c, taken, v, path, o.address, o.port);
    out.vmc.push_back(o);
  }
  const auto streams = c.check.tables(t, "output", "dem_stream");
  std::set<std::string> unix_paths;
  for (std::size_t i = 0; i < streams.size(); ++i) {
    if (streams[i] == nullptr) continue;
    const toml::table& v = *streams[i];
    const std::string path = ConfigChecker::indexed("output.dem_stream", i);
    c.check.allow_keys(v, path, {"address", "port", "unix_path", "rate_hz"});
    DemStreamOptions o;
    if (const auto a = address(c, v, path)) o.address = *a;
    if (const auto p = c.check.integer(v, path, "port", false, 1, 65535))
      o.port = static_cast<std::uint16_t>(*p);
    if (const auto u = c.check.non_empty_string(v, path, "unix_path", false, "a socket path")) {
      o.unix_path = c.resolve(*u);
      c.check_socket_path(v, path, "unix_path", o.unix_path);
      for (const auto* k : {"address", "port"}) {
        if (v.get(k) != nullptr) {
          c.check.error(v.get(k)->source(), path + "." + k,
                        "not valid together with unix_path (the stream goes to one of them)");
        }
      }
      if (!unix_paths.insert(o.unix_path).second) {
        c.check.error(v.get("unix_path")->source(), path + ".unix_path",
                      "'" + o.unix_path + "' is already used by another dem_stream");
      }
    }
    if (const auto r = c.check.number(v, path, "rate_hz", false, 0, 1000)) o.rate_hz = *r;
    if (o.unix_path.empty()) claim(c, taken, v, path, o.address, o.port);
    out.dem_streams.push_back(o);
  }
  const auto dds = c.check.tables(t, "output", "dds");
  std::map<std::pair<std::string, std::uint32_t>, std::string> topics;
  // One Cyclone configuration per domain and process (dds_domain.hpp):
  // the first entry of a domain sets its interfaces and lease.
  std::map<std::uint32_t, std::pair<std::size_t, std::string>> domain_first;  // index, path
  for (std::size_t i = 0; i < dds.size(); ++i) {
    if (dds[i] == nullptr) continue;
    const toml::table& v = *dds[i];
    const std::string path = ConfigChecker::indexed("output.dds", i);
    c.check.allow_keys(v, path, {"station", "domain", "rate_hz", "interfaces", "lease_s"});
    DdsOptions o;
    if (const auto s = c.check.string(v, path, "station", false)) {
      // The station is part of ROS 2 topic names and tf frame ids as
      // written: a name they could not carry is an error with the rule,
      // never rewritten.
      if (is_ros2_name_token(*s)) {
        o.station = *s;
      } else {
        // A suggestion: other characters as '_', no "__", a letter first.
        std::string fixed;
        for (const char ch : *s) {
          const char f = std::isalnum(static_cast<unsigned char>(ch)) == 0 ? '_' : ch;
          if (f != '_' || fixed.empty() || fixed.back() != '_') fixed += f;
        }
        if (!fixed.empty() && std::isalpha(static_cast<unsigned char>(fixed[0])) == 0)
          fixed.insert(0, "s");
        if (!is_ros2_name_token(fixed)) fixed.clear();
        c.check.error(v.get("station")->source(), path + ".station",
                      "'" + *s +
                          "' is not a valid station name: it is a ROS 2 name token in the DDS "
                          "topics rt/<station>/joint_states and the tf frames <station>/<joint>, "
                          "which takes " +
                          std::string(kRos2NameTokenRule) +
                          (fixed.empty() ? std::string() : " (e.g. '" + fixed + "')"));
      }
    }
    if (const auto n = c.check.strings(v, path, "interfaces", false)) o.interfaces = *n;
    if (const auto l = c.check.number(v, path, "lease_s", false, 1, 25)) o.lease_s = *l;
    // DDSI-RTPS maps domain ids 0..232 onto UDP ports.
    if (const auto d = c.check.integer(v, path, "domain", false, 0, 232))
      o.domain = static_cast<std::uint32_t>(*d);
    if (const auto r = c.check.number(v, path, "rate_hz", false, 1, 1000)) o.rate_hz = *r;
    const auto [it, fresh] = topics.emplace(std::make_pair(o.station, o.domain), path);
    if (!fresh) {
      c.check.error(ConfigChecker::where(v, "station"), path + ".station",
                    "station '" + o.station + "' in domain " + std::to_string(o.domain) +
                        " is already published by " + it->second);
    }
    out.dds.push_back(o);
    const auto [first, new_domain] =
        domain_first.emplace(o.domain, std::make_pair(out.dds.size() - 1, path));
    const DdsOptions& f = out.dds[first->second.first];
    if (!new_domain && (f.interfaces != o.interfaces || f.lease_s != o.lease_s)) {
      const char* key = f.interfaces != o.interfaces ? "interfaces" : "lease_s";
      c.check.error(ConfigChecker::where(v, key), path + "." + key,
                    "domain " + std::to_string(o.domain) + " has other interfaces or lease_s in " +
                        first->second.second +
                        " (one DDS configuration per domain: give "
                        "every entry of a domain the same)");
    }
  }
}

}  // namespace config_detail
}  // namespace demtrack::daemon
