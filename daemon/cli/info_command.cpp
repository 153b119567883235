#include "daemon/cli/info_command.hpp"

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iomanip>
#include <map>
#include <ostream>
#include <sstream>

#include "sim/mcap/mcap_reader.hpp"

namespace demtrack::daemon {

namespace {

std::string seconds(std::uint64_t ns) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(3) << static_cast<double>(ns) * 1e-9 << " s";
  return s.str();
}

std::string printable(const std::vector<std::uint8_t>& data, std::size_t max) {
  std::string s;
  for (std::size_t i = 0; i < data.size() && i < max; ++i) {
    const auto c = static_cast<char>(data[i]);
    s += (c >= 0x20 && c < 0x7f) ? c : '.';
  }
  return s;
}

}  // namespace

int run_info(const InfoOptions& o, std::ostream& out, std::ostream& err) {
  using namespace demtrack::mcap;
  ReaderOptions ro;
  ro.streaming = true;
  ro.verify_data = o.check;
  const Reader r = Reader::open_file(o.input, ro);
  if (!r.readable()) {
    err << o.input << ": " << r.first_error() << "\n";
    return 1;
  }
  const Statistics& st = r.summary() && r.summary()->statistics && r.ok() ? *r.summary()->statistics
                                                                          : r.scanned_statistics();
  out << "file:        " << o.input << " (" << r.file_size() << " bytes)\n";
  out << "header:      profile '" << r.header().profile << "', library '" << r.header().library
      << "'\n";
  out << "summary:     " << (r.has_summary() ? "present" : "missing (file not finished?)") << "\n";
  out << "messages:    " << st.message_count << "\n";
  if (st.message_count > 0) {
    out << "time range:  " << st.message_start_time << " … " << st.message_end_time << " ns ("
        << seconds(st.message_end_time - st.message_start_time) << ")\n";
  }

  // Chunks and compression.
  struct Comp {
    std::uint64_t chunks = 0, compressed = 0, uncompressed = 0;
  };
  std::map<std::string, Comp> comp;
  std::uint64_t invalid = 0;
  for (const ChunkInfo& c : r.chunks()) {
    if (!c.valid) ++invalid;
    Comp& x = comp[c.header.compression.empty() ? "none" : c.header.compression];
    ++x.chunks;
    x.compressed += c.header.compressed_size;
    x.uncompressed += c.header.uncompressed_size;
  }
  out << "chunks:      " << r.chunks().size();
  if (invalid) out << " (" << invalid << " damaged)";
  out << "\n";
  for (const auto& [name, x] : comp) {
    out << "  " << std::left << std::setw(6) << name << std::right << " " << x.chunks << " chunks, "
        << x.compressed << " bytes stored, " << x.uncompressed << " uncompressed";
    if (x.compressed > 0) {
      out << std::fixed << std::setprecision(2) << " (ratio "
          << static_cast<double>(x.uncompressed) / static_cast<double>(x.compressed) << ")";
    }
    out << "\n";
  }

  out << "channels:    " << r.channels().size() << "\n";
  for (const auto& [id, ch] : r.channels()) {
    std::string schema = "-";
    if (const auto s = r.schemas().find(ch.schema_id); s != r.schemas().end()) {
      schema = s->second.name + " (" + s->second.encoding + ")";
    }
    const auto n = st.channel_message_counts.find(id);
    out << "  " << std::setw(3) << id << " " << ch.topic << "  [" << ch.message_encoding
        << "] schema " << schema << ", " << (n == st.channel_message_counts.end() ? 0 : n->second)
        << " messages\n";
  }

  std::size_t devices = 0;
  for (const auto& [id, ch] : r.channels()) devices += ch.message_encoding == "demtrack.packet.v1";
  out << "devices:     " << devices << "\n";
  for (const auto& entry : r.channels()) {
    const Channel& ch = entry.second;  // a lambda may not capture a structured binding (clang)
    if (ch.message_encoding != "demtrack.packet.v1") continue;
    const auto get = [&](const char* k) {
      const auto it = ch.metadata.find(k);
      return it == ch.metadata.end() ? std::string("-") : it->second;
    };
    out << "  " << get("device_id") << "  transport " << get("transport") << ", codec "
        << get("codec") << ", profile " << get("profile") << "\n";
  }

  out << "attachments: " << r.attachments().size() << "\n";
  for (const AttachmentInfo& a : r.attachments()) {
    out << "  " << a.attachment.name << "  [" << a.attachment.media_type << "] "
        << a.attachment.data.size() << " bytes at offset " << a.offset << "\n";
  }
  out << "metadata:    " << r.metadata().size() << "\n";
  for (const MetadataInfo& m : r.metadata()) {
    out << "  " << m.metadata.name << "\n";
    for (const auto& [k, v] : m.metadata.metadata) {
      std::vector<std::uint8_t> bytes(v.begin(), v.end());
      out << "    " << k << " = " << printable(bytes, 120) << (v.size() > 120 ? "…" : "") << "\n";
    }
  }

  // Tolerated omissions (a file without summary or chunk indexes) are no
  // damage: listed, counted, exit 0.
  if (r.warning_count() > 0) {
    out << "warnings:    " << r.warning_count() << "\n";
    for (const ReadWarning& w : r.warnings())
      out << "  " << to_string(w.kind) << " at offset " << w.offset << ": " << w.message << "\n";
  }
  if (r.ok()) {
    out << "integrity:   ok\n";
    if (r.opened_from_summary())
      out << "checked:     footer, summary and the records between chunks (--check: the chunks "
             "too)\n";
    return 0;
  }
  out << "integrity:   DAMAGED — " << r.error_count() << " error(s); readable up to offset "
      << r.valid_end() << " of " << r.file_size() << "\n";
  std::size_t shown = 0;
  for (const ReadError& e : r.errors()) {
    if (shown++ >= o.max_errors) {
      out << "  … " << (r.error_count() - o.max_errors) << " more\n";
      break;
    }
    out << "  " << to_string(e.kind) << " at offset " << e.offset << ": " << e.message << "\n";
  }
  err << o.input << ": damaged: " << r.first_error() << "\n";
  return 2;
}

void add_info_command(CLI::App& app, int& exit_code) {
  auto opts = std::make_shared<InfoOptions>();
  CLI::App* cmd = app.add_subcommand(
      "info",
      "Describe a recording: channels, schemas, message counts, time range, devices, "
      "attachments, metadata, chunks; damage with byte offsets.\n"
      "Exit codes: 0 intact, 1 unreadable (missing, not MCAP), 2 damaged or truncated.");
  cmd->add_option("FILE", opts->input, "MCAP recording")->required();
  cmd->add_option("--max-errors", opts->max_errors, "errors to list (all are counted)");
  cmd->add_flag("--check", opts->check,
                "read and check every chunk (CRCs, message indexes), not only the summary");
  cmd->callback([opts, &exit_code] {
    std::ostringstream out;
    std::ostringstream err;
    exit_code = run_info(*opts, out, err);
    std::fputs(out.str().c_str(), stdout);
    std::fputs(err.str().c_str(), stderr);
  });
}

}  // namespace demtrack::daemon
