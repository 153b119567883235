// The DDS domain our participants join, with the Cyclone DDS configuration
// we generate (cyclone_config_xml) instead of whatever CYCLONEDDS_URI or
// Cyclone's defaults say: loopback only unless interfaces are named.
//
// Loopback scope: the interface 127.0.0.1, no multicast, and unicast
// discovery to the peer 127.0.0.1 (Cyclone probes the ports of participant
// indices 0 … kMaxParticipantIndex there), so discovery and data never
// leave the host. Cyclone 0.10 still binds its receive sockets to the
// wildcard address (0.0.0.0) whatever the interface setting; nothing is
// sent elsewhere, and the packaged unit's IPAddressAllow=localhost /
// IPAddressDeny=any keeps anything from arriving (packaging/README.md).
//
// Named interfaces (names like "eth0" or IPv4 addresses): those, with
// Cyclone's multicast discovery (SPDP on 239.255.0.1) — a deliberate
// opening of the domain to the LAN.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace demtrack::daemon {

/// Participant indices the loopback configuration discovers (auto-assigned
/// per process; a host runs at most this many + 1 participants per domain).
inline constexpr int kMaxParticipantIndex = 31;

/// The Cyclone DDS configuration (XML) for `interfaces` (empty = loopback
/// only) and the participant lease (s; Cyclone's Discovery/LeaseDuration:
/// how long a silent participant, and so its writers, stays discovered).
std::string cyclone_config_xml(const std::vector<std::string>& interfaces, double lease_s);

/// A process-wide handle on one domain: the first acquire() creates it with
/// `config_xml`, later ones share it (the first configuration stays), the
/// last release deletes it. A domain someone else created in this process
/// (a plain dds_create_participant) is joined as it is.
class DdsDomain {
 public:
  /// Null and `error` when Cyclone refuses the configuration.
  static std::shared_ptr<DdsDomain> acquire(std::uint32_t id, const std::string& config_xml,
                                            std::string& error);
  ~DdsDomain();
  DdsDomain(const DdsDomain&) = delete;
  DdsDomain& operator=(const DdsDomain&) = delete;
  std::uint32_t id() const { return id_; }

 private:
  DdsDomain(std::uint32_t id, std::int32_t handle) : id_(id), handle_(handle) {}
  std::uint32_t id_;
  std::int32_t handle_;  ///< ours to delete, or 0
};

}  // namespace demtrack::daemon
