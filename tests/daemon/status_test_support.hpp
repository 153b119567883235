// A filled-in StationStatus for the status suites.
#pragma once

#include "daemon/status/station_status.hpp"

namespace demtrack::daemon::test {

inline StationStatus sample_status() {
  StationStatus s;
  s.version = "0.3.0";
  s.config_file = "/etc/demtrack/demtrackd.toml";
  s.source = "live";
  s.now_ns = 123'456'789'012'345;
  s.uptime_s = 3723.5;
  s.output_rate_hz = 100;
  s.frames = 372350;
  s.frame_rate_hz = 99.75;
  s.pipeline_latency_p50_us = 180.25;
  s.pipeline_latency_p99_us = 912;
  DeviceStatus g;
  g.slot = "right_glove";
  g.device_id = "hid:5d70:0000:sn=A1B2:if0";
  g.profile = "5dt-ultra-14-right";
  g.codec = "5dt-ultra";
  g.state = "streaming";
  g.rate_hz = 75.2;
  g.packets = 280000;
  g.drops = 3;
  g.decode_errors = 1;
  g.last_error = "short report: 12 of 30 bytes";
  g.latency_ms = 1.8;
  DeviceStatus imu;
  imu.slot = "left_forearm_imu";
  imu.profile = "xsens-mti-usb";
  imu.codec = "xbus";
  imu.state = "searching";
  imu.reason = "no device matches vid=2639 serial=03880002";
  s.devices = {g, imu};
  s.sides[0] = {20, 18, 31};
  s.sides[1] = {31, 31, 31};
  s.outputs = {{"vmc 127.0.0.1:39539", 223410, 2, 0, "", 0, "not listening", 3470},
               {"dem_stream 127.0.0.1:39600", 372350, 0, 4, "sendto: Message too long", 0, "", 0}};
  s.recording = {
      true, "/var/lib/demtrack/recordings/2026-12-13T06-00-00.mcap", 45'600'000, 812345, 0, ""};
  s.calibration.state = "running";
  s.calibration.step = "Make a fist with both hands.";
  s.calibration.progress = 0.42;
  s.calibration.messages = {"glove left: no samples during 'open'"};
  return s;
}

}  // namespace demtrack::daemon::test
