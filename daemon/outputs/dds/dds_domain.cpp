#include "daemon/outputs/dds/dds_domain.hpp"

#ifdef DEMTRACK_HAVE_CYCLONEDDS

#include <arpa/inet.h>
#include <dds/dds.h>

#include <cmath>
#include <map>
#include <mutex>

namespace demtrack::daemon {

namespace {

std::string xml_escaped(const std::string& s) {
  std::string out;
  for (const char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

bool is_ipv4(const std::string& s) {
  in_addr a{};
  return ::inet_pton(AF_INET, s.c_str(), &a) == 1;
}

std::mutex& domains_mutex() {
  static std::mutex m;
  return m;
}

std::map<std::uint32_t, std::weak_ptr<DdsDomain>>& domains() {
  static std::map<std::uint32_t, std::weak_ptr<DdsDomain>> d;
  return d;
}

}  // namespace

std::string cyclone_config_xml(const std::vector<std::string>& interfaces, double lease_s) {
  const long lease_ms = std::lround(lease_s * 1000.0);
  std::string x = "<CycloneDDS><Domain id=\"any\"><General><Interfaces>";
  if (interfaces.empty()) {
    x += "<NetworkInterface address=\"127.0.0.1\"/>";
  } else {
    for (const std::string& i : interfaces) {
      x += std::string("<NetworkInterface ") + (is_ipv4(i) ? "address" : "name") + "=\"" +
           xml_escaped(i) + "\"/>";
    }
  }
  x += "</Interfaces>";
  if (interfaces.empty()) x += "<AllowMulticast>false</AllowMulticast>";
  x += "</General><Discovery>";
  if (interfaces.empty()) {
    x += "<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>" +
         std::to_string(kMaxParticipantIndex) +
         "</MaxAutoParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers>";
  }
  x += "<LeaseDuration>" + std::to_string(lease_ms) + " ms</LeaseDuration>";
  x += "</Discovery></Domain></CycloneDDS>";
  return x;
}

std::shared_ptr<DdsDomain> DdsDomain::acquire(std::uint32_t id, const std::string& config_xml,
                                              std::string& error) {
  std::lock_guard lock(domains_mutex());
  if (auto d = domains()[id].lock()) return d;
  dds_entity_t handle = dds_create_domain(id, config_xml.c_str());
  if (handle == DDS_RETCODE_PRECONDITION_NOT_MET) {
    handle = 0;  // already there (created by a participant of its own): join it
  } else if (handle < 0) {
    error = "cannot create DDS domain " + std::to_string(id) + " with the generated " +
            "configuration: " + dds_strretcode(handle);
    return nullptr;
  }
  std::shared_ptr<DdsDomain> d(new DdsDomain(id, handle));
  domains()[id] = d;
  return d;
}

DdsDomain::~DdsDomain() {
  if (handle_ > 0) dds_delete(handle_);
}

}  // namespace demtrack::daemon

#endif
