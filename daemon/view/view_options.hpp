// The operator's live view (daemon/view/view_server.hpp): where it
// listens, where its files are, and how hard a client may push it.
// Plain data; the configuration's [view] table fills it
// (daemon/config/README.md).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace demtrack::daemon {

struct ViewOptions {
  bool enabled = true;
  /// Numeric IPv4 address to bind: loopback unless the operator chose
  /// otherwise (the page has control buttons; those answer loopback only).
  std::string address = "127.0.0.1";
  std::uint16_t port = 8080;  ///< 0 = any free port (tests), see ViewServer::port()
  /// The page's own files (index.html, view.js, view.css); "" = found
  /// next to the program (installed, or the source tree of a build tree).
  std::string page_dir;
  /// three.js as Debian's libjs-three installs it, served under /three/.
  std::string three_dir = "/usr/share/javascript/three";
  /// Messages per second to every client (≤ 60): the page's rate, not the
  /// pipeline's (1 kHz output still costs 60 encodes a second).
  double rate_hz = 60;
  /// Messages waiting per client; a client that reads slower loses the
  /// oldest (counted per client), never holds back the others.
  std::size_t client_queue = 8;
  /// WebSocket clients at once; more are refused (counted).
  std::size_t max_clients = 8;
};

}  // namespace demtrack::daemon
