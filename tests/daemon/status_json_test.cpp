// The status JSON document: escaping, non-finite numbers, and a full
// round trip through the reader `demtrack status` uses.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "daemon/status/status_json.hpp"
#include "status_test_support.hpp"

namespace demtrack::daemon {
namespace {

TEST(StatusJson, EscapesQuotesBackslashesAndControls) {
  EXPECT_EQ(json_string("a\"b\\c"), R"("a\"b\\c")");
  EXPECT_EQ(json_string("l1\nl2\tx\r"), R"("l1\nl2\tx\r")");
  EXPECT_EQ(json_string(std::string("\x01\x1b[2J\x7f", 6)), R"("\u0001\u001b[2J\u007f")");
  EXPECT_EQ(json_string(std::string("nul\0x", 5)), R"("nul\u0000x")");
}

TEST(StatusJson, KeepsValidUtf8AndReplacesInvalidBytes) {
  EXPECT_EQ(json_string("µT 30°"), "\"µT 30°\"");
  EXPECT_EQ(json_string("\xF0\x9F\x91\x8D"), "\"\xF0\x9F\x91\x8D\"");  // U+1F44D
  EXPECT_EQ(json_string("a\xFF"
                        "b"),
            R"("a\ufffdb")");                                         // never valid
  EXPECT_EQ(json_string("\xC0\xAF"), R"("\ufffd\ufffd")");            // overlong '/'
  EXPECT_EQ(json_string("\xED\xA0\x80"), R"("\ufffd\ufffd\ufffd")");  // a surrogate
  EXPECT_EQ(json_string("\xE2\x82"), R"("\ufffd\ufffd")");            // truncated
}

TEST(StatusJson, NumbersAreShortestAndNonFiniteIsNull) {
  EXPECT_EQ(json_number(0.1), "0.1");
  EXPECT_EQ(json_number(100), "100");
  EXPECT_EQ(json_number(-2.5e-7), "-2.5e-07");
  EXPECT_EQ(json_number(std::nan("")), "null");
  EXPECT_EQ(json_number(std::numeric_limits<double>::infinity()), "null");
}

TEST(StatusJson, DocumentHasEveryFieldUnderItsName) {
  const std::string j = to_json(test::sample_status());
  for (const char* key :
       {"\"version\":\"0.3.0\"", "\"source\":\"live\"", "\"now_ns\":123456789012345",
        "\"frames\":372350", "\"frame_rate_hz\":99.75", "\"pipeline_latency_p50_us\":180.25",
        "\"slot\":\"right_glove\"", "\"decode_errors\":1", "\"state\":\"searching\"",
        "\"sides\":{\"left\":{\"joints_valid\":20,\"joints_tracked\":18,\"joints_total\":31}",
        "\"name\":\"vmc 127.0.0.1:39539\"", "\"active\":true", "\"bytes\":45600000",
        "\"progress\":0.42", "\"messages\":[\"glove left: no samples during 'open'\"]"}) {
    EXPECT_NE(j.find(key), std::string::npos) << key << " in " << j;
  }
  EXPECT_EQ(j.find('\n'), std::string::npos);
}

TEST(StatusJson, NanNeverReachesTheDocument) {
  StationStatus s = test::sample_status();
  s.frame_rate_hz = std::nan("");
  s.devices[0].latency_ms = -std::numeric_limits<double>::infinity();
  const std::string j = to_json(s);
  EXPECT_EQ(j.find("nan"), std::string::npos);
  EXPECT_EQ(j.find("inf"), std::string::npos);
  EXPECT_NE(j.find("\"frame_rate_hz\":null"), std::string::npos);
  std::string error;
  const auto back = parse_status_json(j, error);
  ASSERT_TRUE(back) << error;
  EXPECT_TRUE(std::isnan(back->frame_rate_hz));
}

TEST(StatusJson, RoundTripsEveryField) {
  StationStatus s = test::sample_status();
  s.devices[0].reason = "quote \" backslash \\ tab \t bell \x07 µ \xF0\x9F\x91\x8D";
  std::string error;
  const auto back = parse_status_json(to_json(s), error);
  ASSERT_TRUE(back) << error;
  // A second serialisation of what was read is byte-identical.
  EXPECT_EQ(to_json(*back), to_json(s));
  EXPECT_EQ(back->devices.at(0).reason, s.devices[0].reason);
  EXPECT_EQ(back->now_ns, s.now_ns);
  EXPECT_EQ(back->sides[0].joints_tracked, 18u);
  EXPECT_EQ(back->outputs.at(1).last_error, "sendto: Connection refused");
  EXPECT_EQ(back->calibration.messages, s.calibration.messages);
}

TEST(StatusJson, ReaderRejectsMalformedDocuments) {
  struct Case {
    const char* text;
    const char* error;
  };
  const Case cases[] = {
      {"", "JSON at byte 0: unexpected end"},
      {"{\"frames\":1", "JSON at byte 11: expected ',' or '}'"},
      {"{\"frames\":1}x", "JSON at byte 12: unexpected text after the document"},
      {"[1,2]", "status: expected a JSON object"},
      {"{\"frames\":\"many\"}", "status 'frames': expected a whole number ≥ 0"},
      {"{\"frames\":-1}", "status 'frames': expected a whole number ≥ 0"},
      {"{\"devices\":[{\"slot\":3}]}", "status 'devices[0].slot': expected a string"},
      {"{\"sides\":{\"left\":[]}}", "status 'sides.left': expected an object"},
      {"{\"source\":\"a\x01\"}", "JSON at byte 13: control character in a string"},
      {"{\"source\":\"\\x\"}", "JSON at byte 13: bad escape"},
      {"{\"a\":tru}", "JSON at byte 5: invalid literal"},
  };
  for (const auto& c : cases) {
    std::string error;
    EXPECT_FALSE(parse_status_json(c.text, error)) << c.text;
    EXPECT_EQ(error, c.error) << c.text;
  }
}

TEST(StatusJson, ReaderIgnoresUnknownKeysAndKeepsDefaults) {
  std::string error;
  const auto s = parse_status_json(R"({"future":{"x":[1,2,{"y":null}]},"source":"replay"})", error);
  ASSERT_TRUE(s) << error;
  EXPECT_EQ(s->source, "replay");
  EXPECT_EQ(s->calibration.state, "none");
  EXPECT_TRUE(s->devices.empty());
}

TEST(StatusJson, ReaderRefusesDeepNesting) {
  std::string deep = "{\"a\":" + std::string(100, '[') + std::string(100, ']') + "}";
  std::string error;
  EXPECT_FALSE(parse_status_json(deep, error));
  EXPECT_NE(error.find("nested too deeply"), std::string::npos) << error;
}

}  // namespace
}  // namespace demtrack::daemon
