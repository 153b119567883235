#include "daemon/cli/recover_command.hpp"

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <ostream>
#include <sstream>

#include "daemon/cli/progress_bar.hpp"
#include "sim/mcap/mcap_recover.hpp"

namespace demtrack::daemon {

std::string default_recover_output(const std::string& input) {
  const std::string ext = ".mcap";
  if (input.size() > ext.size() && input.compare(input.size() - ext.size(), ext.size(), ext) == 0)
    return input.substr(0, input.size() - ext.size()) + ".recovered.mcap";
  return input + ".recovered.mcap";
}

int run_recover(const RecoverOptions& o, std::ostream& out, std::ostream& err) {
  using namespace demtrack::mcap;
  const std::string output = o.output.empty() ? default_recover_output(o.input) : o.output;
  std::error_code ec;
  if (std::filesystem::equivalent(o.input, output, ec)) {
    err << "recover: the output must differ from the input (" << output << ")\n";
    return 1;
  }
  // Streaming: constant memory (a cut file is scanned keeping per chunk
  // only its ChunkInfo; chunks are decompressed again as they are copied).
  ReaderOptions reading;
  reading.streaming = true;
  const Reader in = Reader::open_file(o.input, reading);
  if (!in.readable()) {
    err << o.input << ": " << in.first_error() << "\n";
    return 1;
  }
  std::string why;
  auto file = FileOutput::open(output, why, OpenMode::create_new);
  if (!file) {
    err << output << ": " << why << "\n";
    return 1;
  }
  mcap::RecoverOptions ro;
  const InterruptRequest interrupt;
  ProgressBar bar(err, "recover", o.progress);
  ro.progress = [&](std::uint64_t at, std::uint64_t size) {
    bar.update(static_cast<double>(at) / static_cast<double>(std::max<std::uint64_t>(1, size)),
               std::to_string(at / 1'000'000) + " / " + std::to_string(size / 1'000'000) + " MB");
    return !InterruptRequest::requested();
  };
  const RecoverReport rep = recover(in, *file, ro);
  bar.finish(rep.stopped ? 0.0 : 1.0, rep.stopped ? "interrupted" : "done");
  file.reset();
  if (!rep.ok) {
    err << "recover: " << rep.error << "\n";
    std::filesystem::remove(output, ec);
    return 1;
  }
  out << "saved " << rep.messages << " messages in " << rep.chunks_kept << " chunks, "
      << rep.attachments << " attachments, " << rep.metadata << " metadata records to " << output
      << "\n";
  if (rep.chunks_dropped > 0) out << "dropped " << rep.chunks_dropped << " damaged chunk(s)\n";
  if (rep.ids_renumbered) out << "channel/schema ids renumbered\n";
  if (rep.stopped) {
    err << "recover: interrupted; " << output << " is a valid file with the first " << rep.messages
        << " messages only\n";
    return kExitInterrupted;
  }
  if (in.ok()) {
    out << "input was intact (" << in.file_size() << " bytes)\n";
  } else {
    out << "input readable up to offset " << in.valid_end() << " of " << in.file_size() << " bytes"
        << (rep.input_had_summary ? "" : ", no summary") << "; " << in.error_count()
        << " problem(s), first: " << in.first_error() << "\n";
  }
  return 0;
}

void add_recover_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<RecoverOptions>();
  CLI::App* cmd = app.add_subcommand(
      "recover",
      "Rebuild the index of a cut or damaged recording; says how many messages were saved and "
      "where the input stopped.\n"
      "Exit codes: 0 rebuilt, 1 nothing rebuilt (unreadable input, not MCAP, output not "
      "writable, or it exists: recover never overwrites a file), 130 interrupted (Ctrl-C or "
      "SIGTERM; the output is valid but holds only what was rebuilt by then).\n"
      "Progress on stderr when it is a terminal.");
  cmd->add_option("FILE", opts->input, "damaged MCAP recording")->required();
  cmd->add_option("-o,--output", opts->output, "rebuilt file (default FILE.recovered.mcap)");
  cmd->callback([opts, &exit_code] {
    std::ostringstream out;
    opts->progress = stderr_is_terminal();
    // stderr directly: the progress bar must show while it runs.
    exit_code = run_recover(*opts, out, std::cerr);
    std::fputs(out.str().c_str(), stdout);
  });
}

}  // namespace demtrack::daemon
