#include "daemon/view/view_request.hpp"

#include <array>

namespace demtrack::daemon {

namespace {

constexpr std::string_view kThreePrefix = "/three/";

bool is_name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-' || c == '.';
}

// A relative path of segments of [A-Za-z0-9_.-], none empty, none "." or
// "..", no segment starting with '.': nothing outside the folder and no
// hidden file can be named, whatever the client sends.
bool is_safe_relative(std::string_view p, std::string& reason) {
  if (p.empty()) {
    reason = "empty file name";
    return false;
  }
  std::size_t start = 0;
  while (start <= p.size()) {
    const std::size_t slash = p.find('/', start);
    const std::size_t end = slash == std::string_view::npos ? p.size() : slash;
    const std::string_view seg = p.substr(start, end - start);
    if (seg.empty()) {
      reason = "empty path segment";
      return false;
    }
    if (seg.front() == '.') {
      reason = "path segment starting with '.'";
      return false;
    }
    for (const char c : seg) {
      if (!is_name_char(c)) {
        reason = "character outside [A-Za-z0-9_.-] in the path";
        return false;
      }
    }
    if (slash == std::string_view::npos) break;
    start = slash + 1;
  }
  return true;
}

ViewRequest fixed(ViewRoute get_route, std::string_view method, std::string_view wanted) {
  ViewRequest r;
  r.route = method == wanted ? get_route : ViewRoute::method_not_allowed;
  return r;
}

}  // namespace

ViewRequest route_view_request(std::string_view method, std::string_view path) {
  ViewRequest r;
  if (path.size() > kMaxViewPathBytes) {
    r.route = ViewRoute::bad_request;
    r.reason = "path longer than " + std::to_string(kMaxViewPathBytes) + " bytes";
    return r;
  }
  if (path.empty() || path.front() != '/') {
    r.route = ViewRoute::bad_request;
    r.reason = "path does not start with '/'";
    return r;
  }
  if (path == "/api/status") return fixed(ViewRoute::status, method, "GET");
  if (path == "/api/scene") return fixed(ViewRoute::scene, method, "GET");
  if (path == "/api/calibrate") return fixed(ViewRoute::calibrate, method, "POST");
  if (path == "/api/reset-heading") return fixed(ViewRoute::reset_heading, method, "POST");
  if (path == "/ws") return fixed(ViewRoute::websocket, method, "GET");
  const bool three = path.starts_with(kThreePrefix);
  std::string_view rel = three ? path.substr(kThreePrefix.size()) : path.substr(1);
  if (!three && rel.empty()) rel = "index.html";
  // The page folder is flat: a page file has no '/'.
  if (!three && rel.find('/') != std::string_view::npos) {
    r.route = ViewRoute::not_found;
    r.reason = "no such page file";
    return r;
  }
  if (!is_safe_relative(rel, r.reason)) {
    r.route = ViewRoute::bad_request;
    return r;
  }
  if (method != "GET" && method != "HEAD") {
    r.route = ViewRoute::method_not_allowed;
    return r;
  }
  r.route = three ? ViewRoute::three_file : ViewRoute::page_file;
  r.file = std::string(rel);
  return r;
}

bool is_loopback_address(std::string_view a) {
  if (a == "::1") return true;
  if (a.starts_with("::ffff:")) a.remove_prefix(7);
  // 127.x.y.z with x, y, z one to three digits.
  if (!a.starts_with("127.")) return false;
  int dots = 1;
  int digits = 0;
  for (const char c : a.substr(4)) {
    if (c == '.') {
      if (digits == 0) return false;
      ++dots;
      digits = 0;
    } else if (c >= '0' && c <= '9') {
      if (++digits > 3) return false;
    } else {
      return false;
    }
  }
  return dots == 3 && digits > 0;
}

std::string_view content_type_of(std::string_view file) {
  struct Type {
    std::string_view ext;
    std::string_view type;
  };
  static constexpr std::array<Type, 6> kTypes{{
      {".html", "text/html; charset=utf-8"},
      {".js", "text/javascript; charset=utf-8"},
      {".mjs", "text/javascript; charset=utf-8"},
      {".css", "text/css; charset=utf-8"},
      {".json", "application/json"},
      {".png", "image/png"},
  }};
  for (const auto& t : kTypes)
    if (file.ends_with(t.ext)) return t.type;
  return "application/octet-stream";
}

}  // namespace demtrack::daemon
