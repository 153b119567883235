#include "daemon/outputs/vmc/osc_message.hpp"

#include <bit>
#include <cassert>
#include <cstring>

namespace demtrack::daemon::osc {
namespace {

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  const std::uint8_t b[4] = {static_cast<std::uint8_t>(v >> 24), static_cast<std::uint8_t>(v >> 16),
                             static_cast<std::uint8_t>(v >> 8), static_cast<std::uint8_t>(v)};
  out.insert(out.end(), b, b + 4);
}

void put_u64(std::vector<std::uint8_t>& out, std::uint64_t v) {
  put_u32(out, static_cast<std::uint32_t>(v >> 32));
  put_u32(out, static_cast<std::uint32_t>(v));
}

void put_string(std::vector<std::uint8_t>& out, std::string_view s) {
  assert(s.find('\0') == std::string_view::npos);
  out.insert(out.end(), s.begin(), s.end());
  out.resize(out.size() + (padded_string_size(s.size()) - s.size()), 0);
}

void put_blob(std::vector<std::uint8_t>& out, std::span<const std::uint8_t> b) {
  put_u32(out, static_cast<std::uint32_t>(b.size()));
  out.insert(out.end(), b.begin(), b.end());
  out.resize(out.size() + ((4 - b.size() % 4) % 4), 0);
}

std::size_t arg_size(const Arg& a) {
  struct {
    std::size_t operator()(std::int32_t) const { return 4; }
    std::size_t operator()(float) const { return 4; }
    std::size_t operator()(const Str& s) const { return padded_string_size(s.value.size()); }
    std::size_t operator()(const Blob& b) const {
      return 4 + ((b.value.size() + 3) & ~std::size_t{3});
    }
    std::size_t operator()(std::int64_t) const { return 8; }
    std::size_t operator()(double) const { return 8; }
    std::size_t operator()(TimeTag) const { return 8; }
    std::size_t operator()(bool) const { return 0; }
  } visitor;
  return std::visit(visitor, a);
}

}  // namespace

char type_tag(const Arg& a) {
  struct {
    char operator()(std::int32_t) const { return 'i'; }
    char operator()(float) const { return 'f'; }
    char operator()(const Str&) const { return 's'; }
    char operator()(const Blob&) const { return 'b'; }
    char operator()(std::int64_t) const { return 'h'; }
    char operator()(double) const { return 'd'; }
    char operator()(TimeTag) const { return 't'; }
    char operator()(bool b) const { return b ? 'T' : 'F'; }
  } visitor;
  return std::visit(visitor, a);
}

std::size_t message_size(std::string_view address, std::span<const Arg> args) {
  std::size_t n = padded_string_size(address.size()) + padded_string_size(1 + args.size());
  for (const Arg& a : args) n += arg_size(a);
  return n;
}

void append_message(std::vector<std::uint8_t>& out, std::string_view address,
                    std::span<const Arg> args) {
  assert(!address.empty() && address.front() == '/');
  put_string(out, address);
  // Type tag string: ',' then one character per argument.
  const std::size_t tags = out.size();
  out.resize(tags + padded_string_size(1 + args.size()), 0);
  out[tags] = ',';
  for (std::size_t i = 0; i < args.size(); ++i)
    out[tags + 1 + i] = static_cast<std::uint8_t>(type_tag(args[i]));
  for (const Arg& a : args) {
    if (const auto* i = std::get_if<std::int32_t>(&a)) {
      put_u32(out, static_cast<std::uint32_t>(*i));
    } else if (const auto* f = std::get_if<float>(&a)) {
      put_u32(out, std::bit_cast<std::uint32_t>(*f));
    } else if (const auto* s = std::get_if<Str>(&a)) {
      put_string(out, s->value);
    } else if (const auto* b = std::get_if<Blob>(&a)) {
      put_blob(out, b->value);
    } else if (const auto* h = std::get_if<std::int64_t>(&a)) {
      put_u64(out, static_cast<std::uint64_t>(*h));
    } else if (const auto* d = std::get_if<double>(&a)) {
      put_u64(out, std::bit_cast<std::uint64_t>(*d));
    } else if (const auto* t = std::get_if<TimeTag>(&a)) {
      put_u64(out, t->value);
    }  // bool: T/F carry no data bytes
  }
}

void BundleWriter::begin(std::uint64_t time_tag) {
  start_ = out_.size();
  elements_ = 0;
  put_string(out_, "#bundle");
  put_u64(out_, time_tag);
}

void BundleWriter::add(std::string_view address, std::span<const Arg> args) {
  const std::size_t at = out_.size();
  put_u32(out_, 0);  // size, patched below
  append_message(out_, address, args);
  const auto n = static_cast<std::uint32_t>(out_.size() - at - 4);
  out_[at] = static_cast<std::uint8_t>(n >> 24);
  out_[at + 1] = static_cast<std::uint8_t>(n >> 16);
  out_[at + 2] = static_cast<std::uint8_t>(n >> 8);
  out_[at + 3] = static_cast<std::uint8_t>(n);
  ++elements_;
}

}  // namespace demtrack::daemon::osc
