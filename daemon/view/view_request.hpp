// What an HTTP request to the view asks for, decided from its method and
// path alone (no I/O), so that it can be tested and fuzzed on its own:
// the HTTP and WebSocket framing is civetweb's, the routing and the
// file-name checks are ours.
//
//   GET  /                      → page file index.html
//   GET  /view.js, /view.css    → page files (names [a-z0-9_.-], no "..")
//   GET  /three/<path>          → three.js files under ViewOptions::three_dir
//   GET  /api/status            → the status JSON (daemon/status/status_json.hpp)
//   GET  /api/scene             → the skeleton the page draws
//   POST /api/calibrate         → start the configured calibration plan (loopback only)
//   POST /api/reset-heading     → a heading reset (loopback only)
//   GET  /ws                    → the WebSocket stream (civetweb's handler)
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

namespace demtrack::daemon {

enum class ViewRoute : std::uint8_t {
  page_file = 0,  ///< `file` under the page folder
  three_file,     ///< `file` under the three.js folder
  status,
  scene,
  calibrate,
  reset_heading,
  websocket,
  not_found,           ///< 404
  method_not_allowed,  ///< 405: a known path with the wrong method
  bad_request,         ///< 400: a path we refuse to look at (see reason)
};

struct ViewRequest {
  ViewRoute route = ViewRoute::not_found;
  std::string file;    ///< page_file / three_file: relative, checked path
  std::string reason;  ///< bad_request / not_found: one line for the log and the client
};

/// Longest path we look at (bytes, before any query string).
inline constexpr std::size_t kMaxViewPathBytes = 512;

/// `method` as sent ("GET"); `path` already percent-decoded by civetweb,
/// without the query string. Never throws; any bytes are fine.
ViewRequest route_view_request(std::string_view method, std::string_view path);

/// True when `address` (numeric, as civetweb reports the peer) is a
/// loopback address: 127.0.0.0/8, ::1 or ::ffff:127.x.x.x.
bool is_loopback_address(std::string_view address);

/// Content-Type for a served file name, by its extension.
std::string_view content_type_of(std::string_view file);

}  // namespace demtrack::daemon
