// Bounds the kernel's send buffer of one accepted TCP connection, found by
// its two ends (civetweb does not hand out its sockets).
//
// Why: Linux grows a loopback socket's send buffer to megabytes, so a
// client that stops reading would first be sent seconds of old frames
// that sit in the kernel, and its view would lag by as much once it reads
// again. With the buffer bounded to a few frames, the client's writer
// blocks soon, its drop-oldest queue drops (counted), and what it does
// read is recent.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace demtrack::daemon {

/// Sets SO_SNDBUF to `bytes` on this process's TCP socket whose local port
/// is `local_port` and whose peer is `peer_address`:`peer_port` (numeric
/// IPv4 or IPv6, as civetweb reports it). False when no such socket was
/// found or the option was refused.
bool limit_send_buffer(std::uint16_t local_port, const std::string& peer_address,
                       std::uint16_t peer_port, int bytes);

}  // namespace demtrack::daemon
