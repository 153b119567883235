// The status JSON document: escaping, non-finite numbers, and a full
// round trip through the reader `demtrack status` uses.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

#include "daemon/status/status_json.hpp"
#include "status_test_support.hpp"

namespace demtrack::daemon {
namespace {

// A device's reason as the document writes it, quotes included.
std::string written_reason(const std::string& reason) {
  StationStatus s;
  s.devices.push_back({});
  s.devices[0].reason = reason;
  const std::string j = to_json(s);
  const std::string key = "\"reason\":";
  const auto at = j.find(key) + key.size();
  return j.substr(at, j.find(",\"rate_hz\"") - at);
}

TEST(StatusJson, EscapesQuotesBackslashesAndControls) {
  EXPECT_EQ(written_reason("a\"b\\c"), R"("a\"b\\c")");
  EXPECT_EQ(written_reason("l1\nl2\tx\r"), R"("l1\nl2\tx\r")");
  EXPECT_EQ(written_reason(std::string("\x01\x1b[2J\b\f", 7)), R"("\u0001\u001b[2J\b\f")");
  EXPECT_EQ(written_reason(std::string("nul\0x", 5)), R"("nul\u0000x")");
}

TEST(StatusJson, KeepsValidUtf8AndReplacesInvalidBytes) {
  const std::string fffd = "\xEF\xBF\xBD";  // U+FFFD
  EXPECT_EQ(written_reason("µT 30°"), "\"µT 30°\"");
  EXPECT_EQ(written_reason("\xF0\x9F\x91\x8D"), "\"\xF0\x9F\x91\x8D\"");  // U+1F44D
  EXPECT_EQ(written_reason("a\xFF"
                           "b"),
            "\"a" + fffd + "b\"");                                              // never valid
  EXPECT_EQ(written_reason("\xC0\xAF"), "\"" + fffd + fffd + "\"");             // overlong '/'
  EXPECT_EQ(written_reason("\xED\xA0\x80"), "\"" + fffd + fffd + fffd + "\"");  // a surrogate
  EXPECT_EQ(written_reason("\xE2\x82"), "\"" + fffd + "\"");                    // truncated
}

TEST(StatusJson, NumbersRoundTripBitIdenticalAndNonFiniteIsNull) {
  StationStatus s;
  s.uptime_s = 0.1;
  s.output_rate_hz = 100;
  s.frame_rate_hz = -2.5e-7;
  s.pipeline_latency_p50_us = 0.1 + 0.2;
  s.pipeline_latency_p99_us = std::numeric_limits<double>::infinity();
  s.calibration.progress = std::nan("");
  const std::string j = to_json(s);
  for (const char* key :
       {"\"uptime_s\":0.1,", "\"output_rate_hz\":100.0,", "\"frame_rate_hz\":-2.5e-07,",
        "\"pipeline_latency_p99_us\":null,", "\"progress\":null,"})
    EXPECT_NE(j.find(key), std::string::npos) << key << " in " << j;
  const double awkward[] = {0.1 + 0.2,
                            1.0 / 3,
                            std::numeric_limits<double>::denorm_min(),
                            std::numeric_limits<double>::min(),
                            std::numeric_limits<double>::max(),
                            -123456.789e-300,
                            9007199254740993.0};
  for (const double v : awkward) {
    s.uptime_s = v;
    std::string error;
    const auto back = parse_status_json(to_json(s), error);
    ASSERT_TRUE(back) << error;
    EXPECT_EQ(std::bit_cast<std::uint64_t>(back->uptime_s), std::bit_cast<std::uint64_t>(v)) << v;
  }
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

// Every drop reaches the document with its reason, and a stalled pipeline says so.
TEST(StatusJson, DropsAndStallUnderTheirNames) {
  StationStatus s = test::sample_status();
  s.pipeline_state = "stalled";
  s.pipeline_stalled_s = 2.5;
  s.packet_queue_capacity = 8192;
  s.packet_queue_dropped = 2700;
  s.late_packets = 12;
  s.stale_frames = 1150;
  s.devices[0].drops = 5;
  s.devices[0].drops_queue_full = 3;
  s.devices[0].drops_transport = 2;
  s.devices[0].late_packets = 7;
  s.outputs[0].stale = 1150;
  const std::string j = to_json(s);
  for (const char* key :
       {"\"pipeline_state\":\"stalled\"", "\"pipeline_stalled_s\":2.5",
        "\"packet_queue_capacity\":8192", "\"packet_queue_dropped\":2700", "\"late_packets\":12",
        "\"stale_frames\":1150",
        "\"drops\":5,\"drops_queue_full\":3,\"drops_transport\":2,\"late_packets\":7",
        "\"dropped\":2,\"stale\":1150"}) {
    EXPECT_NE(j.find(key), std::string::npos) << key << " in " << j;
  }
  std::string error;
  const auto back = parse_status_json(j, error);
  ASSERT_TRUE(back) << error;
  EXPECT_EQ(to_json(*back), j);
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
  EXPECT_EQ(back->outputs.at(1).last_error, "sendto: Message too long");
  EXPECT_EQ(back->outputs.at(0).receiver, "not listening");
  EXPECT_EQ(back->outputs.at(0).refused, 3470u);
  EXPECT_EQ(back->calibration.messages, s.calibration.messages);
}

TEST(StatusJson, ReaderRejectsMalformedDocuments) {
  struct Case {
    const char* text;
    const char* error;
  };
  const Case cases[] = {
      {"",
       "JSON at byte 0: syntax error while parsing value - unexpected end of input; expected '[', "
       "'{', or a literal"},
      {"{\"frames\":1",
       "JSON at byte 11: syntax error while parsing object - unexpected end of input; expected "
       "'}'"},
      {"{\"frames\":1}x",
       "JSON at byte 12: syntax error while parsing value - invalid literal; last read: '1}x'; "
       "expected end of input"},
      {"[1,2]", "status: expected a JSON object"},
      {"{\"frames\":\"many\"}", "status 'frames': expected a whole number ≥ 0"},
      {"{\"frames\":-1}", "status 'frames': expected a whole number ≥ 0"},
      {"{\"frames\":1.5}", "status 'frames': expected a whole number ≥ 0"},
      {"{\"sides\":{\"left\":{\"joints_total\":4294967296}}}",
       "status 'sides.left.joints_total': expected a whole number ≤ 4294967295"},
      {"{\"now_ns\":1.5}", "status 'now_ns': expected a whole number of nanoseconds"},
      {"{\"devices\":[{\"slot\":3}]}", "status 'devices[0].slot': expected a string"},
      {"{\"devices\":[{},7]}", "status 'devices[1]': expected an object"},
      {"{\"sides\":{\"left\":[]}}", "status 'sides.left': expected an object"},
      {"{\"source\":\"a\x01\"}",
       "JSON at byte 12: syntax error while parsing value - invalid string: control character "
       "U+0001 (SOH) must be escaped to \\u0001; last read: '\"a<U+0001>'"},
      {"{\"source\":\"\\x\"}",
       "JSON at byte 12: syntax error while parsing value - invalid string: forbidden character "
       "after backslash; last read: '\"\\x'"},
      {"{\"a\":tru}",
       "JSON at byte 8: syntax error while parsing value - invalid literal; last read: "
       "'\"a\":tru}'"},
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
