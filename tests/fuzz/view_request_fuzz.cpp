// libFuzzer target: the live view's request routing and file-name checks
// (daemon/view/view_request.hpp), the part of the HTTP path that is ours
// (civetweb parses the HTTP and WebSocket framing). Input: a method, a
// NUL, then the path (without a NUL: the whole input is the path of a GET).
// Whatever the bytes, a routed file must be a plain relative name that
// stays inside its folder, and every refusal must say why.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string_view>

#include "daemon/view/view_request.hpp"

namespace {

void require(bool ok) {
  if (!ok) std::abort();
}

bool allowed(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-' || c == '.' || c == '/';
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace demtrack::daemon;
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::size_t nul = input.find('\0');
  const std::string_view method = nul == std::string_view::npos ? "GET" : input.substr(0, nul);
  const std::string_view path = nul == std::string_view::npos ? input : input.substr(nul + 1);

  const ViewRequest r = route_view_request(method, path);
  if (r.route == ViewRoute::page_file || r.route == ViewRoute::three_file) {
    require(!r.file.empty() && r.file.front() != '/' && r.file.back() != '/');
    for (const char c : r.file) require(allowed(c));
    require(r.file.find("//") == std::string::npos);
    require(r.file.front() != '.' && r.file.find("/.") == std::string::npos);
    if (r.route == ViewRoute::page_file) require(r.file.find('/') == std::string::npos);
    // Joined to a folder, it stays below it.
    const std::filesystem::path joined =
        (std::filesystem::path("/srv/view") / r.file).lexically_normal();
    require(joined.string().starts_with("/srv/view/"));
  } else {
    require(r.file.empty());
  }
  if (r.route == ViewRoute::bad_request) require(!r.reason.empty());
  if (path.size() > kMaxViewPathBytes) require(r.route == ViewRoute::bad_request);

  (void)is_loopback_address(path);
  require(!content_type_of(path).empty());
  return 0;
}
