// OSC packets read by liblo, the reference C implementation, for tests
// that check what our encoder sent: a third-party reader is a better
// oracle than a decoder of our own, which could share our encoder's
// misreadings of the specification. liblo does the whole reading, bundle
// framing included (lo_server_dispatch_data validates the bundle and
// deserialises each element); this header only copies its view into plain
// values. The product only sends OSC, so liblo is linked to tests only.
#pragma once

#include <lo/lo.h>

#include <cstdint>
#include <cstring>
#include <optional>
#include <span>
#include <string>
#include <variant>
#include <vector>

namespace demtrack::daemon::test {

/// A time tag argument (type tag 't'), NTP 32.32 fixed point.
struct LoTimeTag {
  std::uint64_t value = 0;
};
using LoArg = std::variant<std::int32_t, float, std::string, std::vector<std::uint8_t>,
                           std::int64_t, double, LoTimeTag, bool>;

struct LoMessage {
  std::string address;
  std::string type_tags;  ///< without the leading ','
  std::vector<LoArg> args;
};

/// A packet as liblo dispatched it: its messages in wire order, nested
/// bundles opened.
struct LoPacket {
  bool is_bundle = false;
  std::uint64_t time_tag = 1;  ///< of the outermost bundle (1 = immediately)
  std::vector<LoMessage> messages;
};

struct LoReadResult {
  std::optional<LoPacket> packet;
  std::string error;  ///< liblo's error when it rejected the packet
};

/// One liblo server, used only to dispatch bytes handed to it (its UDP
/// socket never receives: liblo has no public bundle reader without a
/// server).
class LibloReader {
 public:
  LibloReader() {
    server_ = lo_server_new_with_proto(nullptr, LO_UDP, &LibloReader::on_error);
    lo_server_add_method(server_, nullptr, nullptr, &LibloReader::on_message, this);
    lo_server_add_bundle_handlers(server_, &LibloReader::on_bundle_start,
                                  &LibloReader::on_bundle_end, this);
    // Dispatch every bundle now, whatever its time tag: a test reads what
    // was sent, it does not schedule it.
    lo_server_enable_queue(server_, 0, 1);
  }
  ~LibloReader() { lo_server_free(server_); }
  LibloReader(const LibloReader&) = delete;
  LibloReader& operator=(const LibloReader&) = delete;

  bool ok() const { return server_ != nullptr; }

  LoReadResult read(std::span<const std::uint8_t> bytes) {
    LoReadResult result;
    packet_ = LoPacket{};
    depth_ = 0;
    bundles_ = 0;
    last_error() = "";
    if (server_ == nullptr) {
      result.error = "liblo server could not be created";
      return result;
    }
    // liblo takes non-const data; it must not see (or change) the caller's bytes.
    buffer_.assign(bytes.begin(), bytes.end());
    const int used = lo_server_dispatch_data(server_, buffer_.data(), buffer_.size());
    if (used < 0 || static_cast<std::size_t>(used) != bytes.size()) {
      result.error = "liblo rejected the packet (" + std::to_string(used) + ")" +
                     (last_error().empty() ? "" : ": " + last_error());
      return result;
    }
    packet_.is_bundle = bundles_ > 0;
    result.packet = std::move(packet_);
    return result;
  }

 private:
  static std::string& last_error() {
    thread_local std::string error;
    return error;
  }
  static void on_error(int num, const char* msg, const char* where) {
    last_error() =
        std::to_string(num) + " " + (msg ? msg : "") + (where ? std::string(" in ") + where : "");
  }
  static int on_bundle_start(lo_timetag t, void* self_ptr) {
    auto* self = static_cast<LibloReader*>(self_ptr);
    if (self->depth_++ == 0) {
      self->packet_.time_tag = (std::uint64_t{t.sec} << 32) | t.frac;
    }
    ++self->bundles_;
    return 0;
  }
  static int on_bundle_end(void* self_ptr) {
    --static_cast<LibloReader*>(self_ptr)->depth_;
    return 0;
  }
  template <typename T>
  static T read(const unsigned char* p) {
    T v{};
    std::memcpy(&v, p, sizeof v);
    return v;
  }
  static int on_message(const char* path, const char* types, lo_arg** argv, int argc, lo_message,
                        void* self_ptr) {
    auto* self = static_cast<LibloReader*>(self_ptr);
    LoMessage m;
    m.address = path;
    m.type_tags = types;
    for (int i = 0; i < argc; ++i) {
      // liblo points into its packet buffer, which OSC aligns to 4 bytes
      // only: read the values bytewise rather than through lo_arg (whose
      // 64-bit members want 8), which UBSan rightly calls misaligned.
      const auto* raw = reinterpret_cast<const unsigned char*>(argv[i]);
      switch (types[i]) {
        case 'i': m.args.emplace_back(read<std::int32_t>(raw)); break;
        case 'f': m.args.emplace_back(read<float>(raw)); break;
        case 's': m.args.emplace_back(std::string(reinterpret_cast<const char*>(raw))); break;
        case 'b': {
          auto* blob = reinterpret_cast<lo_blob>(argv[i]);
          const auto* data = static_cast<const std::uint8_t*>(lo_blob_dataptr(blob));
          m.args.emplace_back(std::vector<std::uint8_t>(data, data + lo_blob_datasize(blob)));
          break;
        }
        case 'h': m.args.emplace_back(read<std::int64_t>(raw)); break;
        case 'd': m.args.emplace_back(read<double>(raw)); break;
        case 't': {
          const auto t = read<lo_timetag>(raw);
          m.args.emplace_back(LoTimeTag{(std::uint64_t{t.sec} << 32) | t.frac});
          break;
        }
        case 'T': m.args.emplace_back(true); break;
        case 'F': m.args.emplace_back(false); break;
        default: m.args.emplace_back(std::string("unhandled type ") + types[i]); break;
      }
    }
    self->packet_.messages.push_back(std::move(m));
    return 0;
  }

  lo_server server_ = nullptr;
  std::vector<std::uint8_t> buffer_;
  LoPacket packet_;
  int depth_ = 0;
  int bundles_ = 0;
};

/// Reads one packet with this thread's reader (one liblo server per
/// thread instead of one per packet).
inline LoReadResult liblo_read(std::span<const std::uint8_t> bytes) {
  thread_local LibloReader reader;
  return reader.read(bytes);
}

}  // namespace demtrack::daemon::test
