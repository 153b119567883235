// The live view's routing and file-name checks (daemon/view/view_request.hpp):
// what each path is, and that no path names a file outside the two folders.
#include "daemon/view/view_request.hpp"

#include <gtest/gtest.h>

#include <string>

namespace demtrack::daemon {
namespace {

TEST(ViewRequest, RoutesThePageItsFilesAndTheApi) {
  EXPECT_EQ(route_view_request("GET", "/").route, ViewRoute::page_file);
  EXPECT_EQ(route_view_request("GET", "/").file, "index.html");
  EXPECT_EQ(route_view_request("GET", "/view.js").file, "view.js");
  EXPECT_EQ(route_view_request("HEAD", "/view.css").route, ViewRoute::page_file);
  const auto three = route_view_request("GET", "/three/examples/js/controls/OrbitControls.js");
  EXPECT_EQ(three.route, ViewRoute::three_file);
  EXPECT_EQ(three.file, "examples/js/controls/OrbitControls.js");
  EXPECT_EQ(route_view_request("GET", "/api/status").route, ViewRoute::status);
  EXPECT_EQ(route_view_request("GET", "/api/scene").route, ViewRoute::scene);
  EXPECT_EQ(route_view_request("POST", "/api/calibrate").route, ViewRoute::calibrate);
  EXPECT_EQ(route_view_request("POST", "/api/reset-heading").route, ViewRoute::reset_heading);
  EXPECT_EQ(route_view_request("GET", "/ws").route, ViewRoute::websocket);
}

TEST(ViewRequest, WrongMethodsAreRefused) {
  EXPECT_EQ(route_view_request("GET", "/api/calibrate").route, ViewRoute::method_not_allowed);
  EXPECT_EQ(route_view_request("POST", "/api/status").route, ViewRoute::method_not_allowed);
  EXPECT_EQ(route_view_request("DELETE", "/view.js").route, ViewRoute::method_not_allowed);
  EXPECT_EQ(route_view_request("", "/").route, ViewRoute::method_not_allowed);
}

TEST(ViewRequest, NoPathLeavesItsFolder) {
  for (const char* p : {"/../etc/passwd", "/three/../../etc/passwd", "/three/a/../../x.js",
                        "/three/./three.js", "/.hidden", "/three/.git/config", "/three//three.js",
                        "/three/", "/view.js\\..", "/%2e%2e/x", "/a b.js"}) {
    const ViewRequest r = route_view_request("GET", p);
    EXPECT_TRUE(r.route == ViewRoute::bad_request || r.route == ViewRoute::not_found) << p;
    EXPECT_TRUE(r.file.empty()) << p;
    EXPECT_FALSE(r.reason.empty()) << p;
  }
  // The page folder is flat.
  EXPECT_EQ(route_view_request("GET", "/sub/index.html").route, ViewRoute::not_found);
}

TEST(ViewRequest, OddBytesAndLongPathsAreBadRequests) {
  EXPECT_EQ(route_view_request("GET", "").route, ViewRoute::bad_request);
  EXPECT_EQ(route_view_request("GET", "view.js").route, ViewRoute::bad_request);
  EXPECT_EQ(route_view_request("GET", std::string("/a\0b", 4)).route, ViewRoute::bad_request);
  EXPECT_EQ(route_view_request("GET", "/\xff\xfe").route, ViewRoute::bad_request);
  const std::string longest = "/" + std::string(kMaxViewPathBytes - 1, 'a');
  EXPECT_EQ(route_view_request("GET", longest).route, ViewRoute::page_file);
  const ViewRequest too_long = route_view_request("GET", longest + "a");
  EXPECT_EQ(too_long.route, ViewRoute::bad_request);
  EXPECT_NE(too_long.reason.find("longer than 512"), std::string::npos) << too_long.reason;
}

TEST(ViewRequest, LoopbackAddresses) {
  for (const char* a : {"127.0.0.1", "127.1.2.3", "::1", "::ffff:127.0.0.1"})
    EXPECT_TRUE(is_loopback_address(a)) << a;
  for (const char* a : {"", "10.0.0.1", "128.0.0.1", "127.0.0", "127.0.0.1.5", "127.0.0.1x",
                        "127..0.1", "127.0.0.1234", "::2", "::ffff:10.0.0.1", "192.168.0.127"})
    EXPECT_FALSE(is_loopback_address(a)) << a;
}

TEST(ViewRequest, ContentTypes) {
  EXPECT_EQ(content_type_of("index.html"), "text/html; charset=utf-8");
  EXPECT_EQ(content_type_of("three.min.js"), "text/javascript; charset=utf-8");
  EXPECT_EQ(content_type_of("view.css"), "text/css; charset=utf-8");
  EXPECT_EQ(content_type_of("blob"), "application/octet-stream");
}

}  // namespace
}  // namespace demtrack::daemon
