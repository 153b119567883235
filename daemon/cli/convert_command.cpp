#include "daemon/cli/convert_command.hpp"

#include <sys/stat.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <ostream>
#include <sstream>

#include "daemon/cli/progress_bar.hpp"
#include "sim/recording/recording_convert.hpp"

namespace demtrack::daemon {

int run_convert(const ConvertCommandOptions& o, std::ostream& out, std::ostream& err) {
  using namespace demtrack::mcap;
  ReaderOptions ro;
  ro.streaming = true;  // constant memory: chunks read as they are converted
  const Reader in = Reader::open_file(o.input, ro);
  if (!in.readable()) {
    err << o.input << ": " << in.first_error() << "\n";
    return 1;
  }
  struct stat st {};
  if (::stat(o.input.c_str(), &st) != 0) {
    err << o.input << ": " << errno_text(errno) << "\n";
    return 1;
  }
  std::string why;
  auto file = FileOutput::open(o.output, why, OpenMode::create_new);
  if (!file) {
    err << o.output << ": " << why << "\n";
    return 1;
  }
  const Statistics& stats = in.summary() && in.summary()->statistics ? *in.summary()->statistics
                                                                     : in.scanned_statistics();
  const InterruptRequest interrupt;
  ProgressBar bar(err, "convert", o.progress);
  ConvertOptions co;
  co.first_message_wall_ns = o.wall_clock_ns;
  co.input_mtime_ns =
      static_cast<std::int64_t>(st.st_mtim.tv_sec) * 1'000'000'000 + st.st_mtim.tv_nsec;
  co.progress = [&](std::uint64_t done) {
    bar.update(static_cast<double>(done) /
                   static_cast<double>(std::max<std::uint64_t>(1, stats.message_count)),
               std::to_string(done) + " / " + std::to_string(stats.message_count) + " messages");
    return !InterruptRequest::requested();
  };
  const ConvertReport rep = convert_recording(in, std::move(file), co);
  bar.finish(rep.ok && !rep.stopped ? 1.0 : 0.0, rep.stopped ? "interrupted" : "done");
  if (!rep.ok) {
    err << "convert: " << o.input << ": " << rep.error << "\n";
    std::error_code ec;
    std::filesystem::remove(o.output, ec);  // ours: created above, never a user's file
    return 1;
  }
  out << "converted " << rep.messages << " messages (" << rep.bones
      << " /agent/bones and /agent/root_pose rebuilt from /tf) to " << o.output
      << "; log times = recorded + " << rep.offset_ns << " ns"
      << (rep.estimated_clock ? " (wall clock estimated from the input's modification time)" : "")
      << "\n";
  if (rep.undecodable > 0 || rep.skipped_channels > 0)
    out << "left out " << rep.undecodable << " undecodable message(s) and " << rep.skipped_channels
        << " unknown channel(s); first: " << rep.first_problem << "\n";
  if (rep.stopped) {
    err << "convert: interrupted; " << o.output << " is a valid file with the first "
        << rep.messages << " messages only\n";
    return kExitInterrupted;
  }
  return 0;
}

void add_convert_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<ConvertCommandOptions>();
  CLI::App* cmd = app.add_subcommand(
      "convert",
      "Rewrite a recording of the older format (v1 layouts, monotonic log times) in the current "
      "one: protobuf channels Foxglove and Lichtblick open, wall-clock log times; it replays to "
      "the same frames.\n"
      "Exit codes: 0 converted, 1 not converted (unreadable input, already current, NEW exists: "
      "convert never overwrites a file), 130 interrupted (NEW is valid with what was converted).\n"
      "Progress on stderr when it is a terminal.");
  cmd->add_option("OLD", opts->input, "recording of the older format")->required();
  cmd->add_option("NEW", opts->output, "file to create")->required();
  cmd->add_option("--wall-clock", opts->wall_clock_ns,
                  "CLOCK_REALTIME ns of the first message (default: from OLD's modification "
                  "time, the wall clock of its last message)")
      ->check(CLI::Range(std::int64_t{0}, std::int64_t{4'000'000'000'000'000'000}));
  cmd->callback([opts, &exit_code] {
    std::ostringstream out;
    opts->progress = stderr_is_terminal();
    exit_code = run_convert(*opts, out, std::cerr);
    std::fputs(out.str().c_str(), stdout);
  });
}

}  // namespace demtrack::daemon
