// golden_check FILE.mcap EXPECTED: replays the recording through the
// pipeline (sim/recording/replay_source.hpp, as fast as possible) and compares the
// summary (golden_summary.hpp) with EXPECTED. Exit 0 when equal; 1 with
// the first differing line when the output changed (the actual summary is
// written to ACTUAL, the third argument, when given); 2 when the files
// cannot be read.
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "sim/recording/replay_source.hpp"
#include "tests/golden/golden_summary.hpp"

int main(int argc, char** argv) {
  if (argc < 3) {
    std::cerr << "usage: golden_check FILE.mcap EXPECTED [ACTUAL]\n";
    return 2;
  }
  std::ifstream in(argv[2], std::ios::binary);
  if (!in) {
    std::cerr << argv[2] << ": cannot read (run tests/golden/regenerate)\n";
    return 2;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string expected = ss.str();

  std::string error;
  demtrack::sim::ReplayOptions o;
  o.speed = 0;
  auto src = demtrack::sim::ReplaySource::open_file(argv[1], o, error);
  if (!src) {
    std::cerr << error << "\n";
    return 2;
  }
  if (src->reader_error_count() > 0) {
    std::cerr << argv[1] << ": the recording is damaged: "
              << demtrack::mcap::to_string(src->reader_errors().front().kind) << " at offset "
              << src->reader_errors().front().offset << ": " << src->reader_errors().front().message
              << "\n";
    return 2;
  }
  demtrack::golden::Summary summary;
  src->run([&](const demtrack::fusion::Frame& f) { summary.add(f); });
  const std::string actual = summary.text();
  if (argc > 3) std::ofstream(argv[3], std::ios::binary) << actual;
  if (actual == expected) {
    std::cout << argv[1] << ": " << summary.frames() << " frames, output unchanged\n";
    return 0;
  }
  std::istringstream a(actual), e(expected);
  std::string la, le;
  int line = 0;
  for (;;) {
    ++line;
    const bool ga = static_cast<bool>(std::getline(a, la));
    const bool ge = static_cast<bool>(std::getline(e, le));
    if (!ga && !ge) break;
    if (!ga || !ge || la != le) {
      std::cerr << argv[1] << ": replay output changed; first difference at line " << line << " of "
                << argv[2] << ":\n  expected: " << (ge ? le : "<end>")
                << "\n  actual:   " << (ga ? la : "<end>") << "\n"
                << "If the change is intended, run tests/golden/regenerate.\n";
      return 1;
    }
  }
  return 1;
}
