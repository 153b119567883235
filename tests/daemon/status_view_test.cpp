// The terminal view: what it shows (content, not exact layout), its width
// limit, sanitising, and the redraw sequence.
#include <gtest/gtest.h>

#include <cmath>

#include "daemon/status/status_view.hpp"
#include "status_test_support.hpp"

namespace demtrack::daemon {
namespace {

std::string joined(const std::vector<std::string>& lines) {
  std::string s;
  for (const auto& l : lines) s += l + "\n";
  return s;
}

std::size_t code_points(const std::string& s) {
  std::size_t n = 0;
  for (const char c : s) n += (static_cast<unsigned char>(c) & 0xC0) != 0x80;
  return n;
}

TEST(StatusView, ShowsDevicesSidesOutputsRecordingAndCalibration) {
  const auto lines = render_status(test::sample_status());
  const std::string text = joined(lines);
  for (const char* s : {"demtrackd 0.3.0",
                        "live",
                        "up 1h02m03s",
                        "frames 372350 @ 99.8/100 Hz",
                        "p50 180 us",
                        "p99 912 us",
                        "right_glove",
                        "streaming",
                        "75.2",
                        "! short report: 12 of 30 bytes",
                        "left_forearm_imu",
                        "searching",
                        "no device matches vid=2639",
                        "left 20/31 valid, 18 tracked",
                        "right 31/31 valid, 31 tracked",
                        "output vmc 127.0.0.1:39539  frames 223410  dropped 2",
                        "! sendto: Message too long",
                        "  receiver not listening (frames go out once it runs)",
                        "45.6 MB",
                        "812345 msgs",
                        "calibration running 42%",
                        "Make a fist with both hands.",
                        "glove left: no samples during 'open'"}) {
    EXPECT_NE(text.find(s), std::string::npos) << "missing '" << s << "' in\n" << text;
  }
  // The device row carries drops and decode errors in its columns.
  const auto row = std::find_if(lines.begin(), lines.end(), [](const std::string& l) {
    return l.rfind("right_glove", 0) == 0;
  });
  ASSERT_NE(row, lines.end());
  EXPECT_NE(row->find("      3       1     1.8"), std::string::npos) << *row;
}

// A stalled pipeline and every drop, with its reason, are on the screen.
TEST(StatusView, ShowsAStalledPipelineAndTheDropsWithTheirReasons) {
  StationStatus s = test::sample_status();
  s.pipeline_state = "stalled";
  s.pipeline_stalled_s = 2.34;
  s.packet_queue_capacity = 8192;
  s.packet_queue_dropped = 2700;
  s.late_packets = 12;
  s.stale_frames = 1150;
  s.outputs[0].stale = 1150;
  const std::string text = joined(render_status(s));
  for (const char* want : {"! pipeline stalled 2.3 s",
                           "dropped: 2700 packets queue full (of 8192), 12 late, 1150 stale frames",
                           "output vmc 127.0.0.1:39539  frames 223410  dropped 2  stale 1150"}) {
    EXPECT_NE(text.find(want), std::string::npos) << "missing '" << want << "' in\n" << text;
  }
  // A running pipeline without losses shows neither line.
  const std::string calm = joined(render_status(test::sample_status()));
  EXPECT_EQ(calm.find("pipeline stalled"), std::string::npos) << calm;
  EXPECT_EQ(calm.find("dropped:"), std::string::npos) << calm;
}

TEST(StatusView, OneLineSummaryForSystemd) {
  StationStatus s = test::sample_status();
  s.packet_queue_dropped = 9;
  s.stale_frames = 4;
  EXPECT_EQ(status_summary(s),
            "372350 frames at 99.8 Hz, 1/2 devices streaming, dropped 9 packets, 4 stale frames");
  s.pipeline_state = "stalled";
  s.pipeline_stalled_s = 2.31;
  EXPECT_EQ(status_summary(s).rfind("pipeline stalled 2.3 s; 372350 frames", 0), 0U)
      << status_summary(s);
}

TEST(StatusView, EveryLineFitsTheWidth) {
  StationStatus s = test::sample_status();
  s.devices[0].last_error = std::string(300, 'x');
  s.config_file = "/very/long/" + std::string(200, 'c') + "/µµµµµµµµµµ.toml";
  for (const std::size_t width : {40u, 80u, 132u}) {
    for (const auto& l : render_status(s, width)) {
      EXPECT_LE(code_points(l), width) << l;
      EXPECT_EQ(l.find('\n'), std::string::npos);
    }
  }
}

TEST(StatusView, CutsOnlyBetweenCodePoints) {
  StationStatus s;
  s.source = std::string(100, 'a');
  s.version = "µ";
  const auto lines = render_status(s, 40);
  // "demtrackd µ  aaaa...": the cut keeps the two-byte µ whole.
  EXPECT_EQ(code_points(lines[0]), 40u);
  EXPECT_EQ(lines[0].substr(0, 12), "demtrackd µ");
}

TEST(StatusView, SanitisesControlCharactersFromDevices) {
  StationStatus s = test::sample_status();
  s.devices[0].last_error = "evil\x1b[2Jtext";
  s.devices[1].slot = "a\rb";
  const std::string text = joined(render_status(s));
  EXPECT_EQ(text.find('\x1b'), std::string::npos);
  EXPECT_EQ(text.find('\r'), std::string::npos);
  EXPECT_NE(text.find("evil?[2Jtext"), std::string::npos);
}

TEST(StatusView, NanShowsAsDash) {
  StationStatus s = test::sample_status();
  s.frame_rate_hz = std::nan("");
  s.devices[0].rate_hz = std::nan("");
  const std::string text = joined(render_status(s));
  EXPECT_EQ(text.find("nan"), std::string::npos);
  EXPECT_NE(text.find("frames 372350 @ -/100 Hz"), std::string::npos) << text;
}

TEST(StatusView, IdleStationSaysWhatIsMissing) {
  const std::string text = joined(render_status(StationStatus{}));
  EXPECT_NE(text.find("devices: none configured"), std::string::npos);
  EXPECT_NE(text.find("outputs: none"), std::string::npos);
  EXPECT_NE(text.find("recording off"), std::string::npos);
  EXPECT_NE(text.find("calibration none"), std::string::npos);
}

TEST(StatusView, RecordingStoppedShowsWhy) {
  StationStatus s;
  s.recording.error = "disk full";
  EXPECT_NE(joined(render_status(s)).find("recording stopped: disk full"), std::string::npos);
}

TEST(StatusView, Formatting) {
  EXPECT_EQ(format_duration(12.9), "12s");
  EXPECT_EQ(format_duration(245), "4m05s");
  EXPECT_EQ(format_duration(3723), "1h02m03s");
  EXPECT_EQ(format_duration(std::nan("")), "0s");
  EXPECT_EQ(format_bytes(950), "950 B");
  EXPECT_EQ(format_bytes(12'345), "12.3 kB");
  EXPECT_EQ(format_bytes(4'500'000), "4.5 MB");
  EXPECT_EQ(format_bytes(1'200'000'000), "1.2 GB");
}

// The terminal's size: 60×20, 80×24 and 160×50 each fit, lines within the
// width, the header kept, the calibration step n/m and its instruction
// wrapped at words, not cut.
TEST(StatusView, FitsTheTerminalAtEachSize) {
  StationStatus s = test::sample_status();
  s.calibration.step_number = 3;
  s.calibration.steps = 9;
  s.calibration.step =
      "Stand in a T-pose: arms straight out to the sides, palms down, fingers together and "
      "straight, and hold still until the bar is full.";
  for (const auto& [w, h] : {std::pair<std::size_t, std::size_t>{60, 20}, {80, 24}, {160, 50}}) {
    const auto lines = render_status(s, w, h - 1);
    ASSERT_LE(lines.size(), h - 1) << w << "x" << h;
    EXPECT_TRUE(lines.front().starts_with("demtrackd 0.3.0")) << w;
    std::string text;
    for (const auto& l : lines) {
      EXPECT_LE(l.size(), w) << l;  // ASCII here: bytes are columns
      text += l + " ";
    }
    EXPECT_NE(text.find("calibration running step 3/9 42%"), std::string::npos) << text;
    // Every word of the instruction is there whole.
    for (const char* word : {"T-pose:", "palms", "together", "straight,", "full."}) {
      EXPECT_NE(text.find(std::string(" ") + word + " "), std::string::npos)
          << w << "x" << h << " lost '" << word << "' in\n"
          << text;
    }
  }
}

TEST(StatusView, ATooShortTerminalDropsDetailsFirstThenSaysWhatIsHidden) {
  StationStatus s = test::sample_status();
  const auto all = render_status(s, 80);
  const auto fitted = render_status(s, 80, all.size() - 1);
  ASSERT_EQ(fitted.size(), all.size() - 1);
  EXPECT_EQ(fitted.front(), all.front());
  // A device's reason line went, its error line stayed.
  std::string text;
  for (const auto& l : fitted) text += l + "\n";
  EXPECT_NE(text.find("! short report: 12 of 30 bytes"), std::string::npos) << text;
  const auto tiny = render_status(s, 80, 5);
  ASSERT_EQ(tiny.size(), 5U);
  EXPECT_EQ(tiny.front(), all.front());
  EXPECT_TRUE(tiny.back().starts_with("... ")) << tiny.back();
  EXPECT_NE(tiny.back().find("more lines"), std::string::npos) << tiny.back();
}

}  // namespace
}  // namespace demtrack::daemon
