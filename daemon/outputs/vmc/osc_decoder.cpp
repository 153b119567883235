#include "daemon/outputs/vmc/osc_decoder.hpp"

#include <bit>
#include <cstring>
#include <string_view>

namespace demtrack::daemon::osc {
namespace {

class Reader {
 public:
  Reader(std::span<const std::uint8_t> b, std::size_t base) : b_(b), base_(base) {}
  bool done() const { return pos_ == b_.size(); }
  std::size_t offset() const { return base_ + pos_; }
  std::size_t remaining() const { return b_.size() - pos_; }

  bool u32(std::uint32_t& v) {
    if (remaining() < 4) return fail("truncated 32-bit value");
    v = (std::uint32_t{b_[pos_]} << 24) | (std::uint32_t{b_[pos_ + 1]} << 16) |
        (std::uint32_t{b_[pos_ + 2]} << 8) | std::uint32_t{b_[pos_ + 3]};
    pos_ += 4;
    return true;
  }
  bool u64(std::uint64_t& v) {
    std::uint32_t hi = 0, lo = 0;
    if (!u32(hi) || !u32(lo)) return false;
    v = (std::uint64_t{hi} << 32) | lo;
    return true;
  }
  bool string(std::string& s) {
    const std::uint8_t* start = b_.data() + pos_;
    const void* nul = std::memchr(start, 0, remaining());
    if (nul == nullptr) return fail("string without NUL terminator");
    const std::size_t len = static_cast<std::size_t>(static_cast<const std::uint8_t*>(nul) - start);
    const std::size_t padded = (len + 4) & ~std::size_t{3};
    if (padded > remaining()) return fail("string padding runs past the end");
    for (std::size_t i = len; i < padded; ++i) {
      if (start[i] != 0) return fail("non-zero string padding");
    }
    s.assign(reinterpret_cast<const char*>(start), len);
    pos_ += padded;
    return true;
  }
  bool blob(std::vector<std::uint8_t>& v) {
    std::uint32_t n = 0;
    if (!u32(n)) return false;
    const std::size_t padded = (std::size_t{n} + 3) & ~std::size_t{3};
    if (padded > remaining()) return fail("blob runs past the end");
    v.assign(b_.begin() + static_cast<std::ptrdiff_t>(pos_),
             b_.begin() + static_cast<std::ptrdiff_t>(pos_ + n));
    pos_ += padded;
    return true;
  }
  bool bytes(std::size_t n, std::span<const std::uint8_t>& out) {
    if (n > remaining()) return fail("element runs past the end");
    out = b_.subspan(pos_, n);
    pos_ += n;
    return true;
  }
  bool fail(const char* what) {
    if (error_.empty()) error_ = std::string(what) + " at byte " + std::to_string(offset());
    return false;
  }
  std::string& error() { return error_; }

 private:
  std::span<const std::uint8_t> b_;
  std::size_t base_;
  std::size_t pos_ = 0;
  std::string error_;
};

bool decode_message(std::span<const std::uint8_t> bytes, std::size_t base, DecodedMessage& m,
                    std::string& error) {
  Reader r(bytes, base);
  auto failed = [&] {
    error = r.error();
    return false;
  };
  if (!r.string(m.address)) return failed();
  if (m.address.empty() || m.address.front() != '/') {
    r.fail("address pattern does not start with '/'");
    return failed();
  }
  std::string tags;
  if (r.done()) {
    // OSC 1.0 lets old senders omit the type tag string; we never do, and
    // a receiver of ours treats it as a message without arguments.
    return true;
  }
  if (!r.string(tags)) return failed();
  if (tags.empty() || tags.front() != ',') {
    r.fail("type tag string does not start with ','");
    return failed();
  }
  m.type_tags = tags.substr(1);
  for (const char t : m.type_tags) {
    switch (t) {
      case 'i': {
        std::uint32_t v = 0;
        if (!r.u32(v)) return failed();
        m.args.emplace_back(static_cast<std::int32_t>(v));
        break;
      }
      case 'f': {
        std::uint32_t v = 0;
        if (!r.u32(v)) return failed();
        m.args.emplace_back(std::bit_cast<float>(v));
        break;
      }
      case 's': {
        std::string s;
        if (!r.string(s)) return failed();
        m.args.emplace_back(std::move(s));
        break;
      }
      case 'b': {
        std::vector<std::uint8_t> b;
        if (!r.blob(b)) return failed();
        m.args.emplace_back(std::move(b));
        break;
      }
      case 'h': {
        std::uint64_t v = 0;
        if (!r.u64(v)) return failed();
        m.args.emplace_back(static_cast<std::int64_t>(v));
        break;
      }
      case 'd': {
        std::uint64_t v = 0;
        if (!r.u64(v)) return failed();
        m.args.emplace_back(std::bit_cast<double>(v));
        break;
      }
      case 't': {
        std::uint64_t v = 0;
        if (!r.u64(v)) return failed();
        m.args.emplace_back(DecodedTimeTag{v});
        break;
      }
      case 'T': m.args.emplace_back(true); break;
      case 'F': m.args.emplace_back(false); break;
      default:
        error = std::string("unsupported type tag '") + t + "' in message " + m.address;
        return false;
    }
  }
  if (!r.done()) {
    r.fail("bytes left after the last argument");
    return failed();
  }
  return true;
}

bool decode_element(std::span<const std::uint8_t> bytes, std::size_t base, int depth,
                    DecodedPacket& p, std::string& error) {
  if (bytes.size() % 4 != 0) {
    error = "element size " + std::to_string(bytes.size()) + " is not a multiple of 4 at byte " +
            std::to_string(base);
    return false;
  }
  if (bytes.size() >= 8 && std::memcmp(bytes.data(), "#bundle\0", 8) == 0) {
    if (depth <= 0) {
      error = "bundles nested too deep at byte " + std::to_string(base);
      return false;
    }
    Reader r(bytes, base);
    std::string tag;
    std::uint64_t time_tag = 0;
    if (!r.string(tag) || !r.u64(time_tag)) {
      error = r.error();
      return false;
    }
    while (!r.done()) {
      std::uint32_t n = 0;
      std::span<const std::uint8_t> element;
      const std::size_t at = r.offset() + 4;
      if (!r.u32(n) || !r.bytes(n, element)) {
        error = r.error();
        return false;
      }
      if (!decode_element(element, at, depth - 1, p, error)) return false;
    }
    return true;
  }
  DecodedMessage m;
  if (!decode_message(bytes, base, m, error)) return false;
  p.messages.push_back(std::move(m));
  return true;
}

}  // namespace

DecodeResult decode_packet(std::span<const std::uint8_t> bytes, int max_depth) {
  DecodeResult result;
  DecodedPacket p;
  if (bytes.empty()) {
    result.error = "empty packet";
    return result;
  }
  p.is_bundle = bytes.size() >= 8 && std::memcmp(bytes.data(), "#bundle\0", 8) == 0;
  if (p.is_bundle && bytes.size() >= 16) {
    p.time_tag = 0;
    for (std::size_t i = 8; i < 16; ++i) p.time_tag = (p.time_tag << 8) | bytes[i];
  }
  if (!decode_element(bytes, 0, max_depth, p, result.error)) return result;
  result.packet = std::move(p);
  return result;
}

}  // namespace demtrack::daemon::osc
