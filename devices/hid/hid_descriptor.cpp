#include "devices/hid/hid_descriptor.hpp"

#include <algorithm>
#include <string_view>
#include <utility>

#include "devices/hid_text.hpp"

namespace demtrack::hid {

const Report* ReportDescriptor::find(ReportType type, std::uint8_t id) const {
  for (const Report& r : reports) {
    if (r.type == type && r.id == id) return &r;
  }
  return nullptr;
}

bool ReportDescriptor::within(const Field& field, std::uint32_t collection_usage) const {
  return std::any_of(field.collection_path.begin(), field.collection_path.end(), [&](int c) {
    return collections[static_cast<std::size_t>(c)].usage == collection_usage;
  });
}

namespace {

// Item types and tags (HID 1.11 §6.2.2.4-6.2.2.8).
enum : std::uint8_t { kMain = 0, kGlobal = 1, kLocal = 2, kReserved = 3 };
enum : std::uint8_t {
  kInput = 0x8,
  kOutput = 0x9,
  kCollection = 0xA,
  kFeature = 0xB,
  kEndCollection = 0xC
};
enum : std::uint8_t {
  kUsagePage = 0x0,
  kLogicalMin = 0x1,
  kLogicalMax = 0x2,
  kPhysicalMin = 0x3,
  kPhysicalMax = 0x4,
  kUnitExponent = 0x5,
  kUnit = 0x6,
  kReportSize = 0x7,
  kReportId = 0x8,
  kReportCount = 0x9,
  kPush = 0xA,
  kPop = 0xB,
};
enum : std::uint8_t {
  kUsage = 0x0,
  kUsageMin = 0x1,
  kUsageMax = 0x2,
  kDesignatorIndex = 0x3,
  kDesignatorMin = 0x4,
  kDesignatorMax = 0x5,
  kStringIndex = 0x7,
  kStringMin = 0x8,
  kStringMax = 0x9,
  kDelimiter = 0xA,
};
constexpr std::uint8_t kLongItemTag = 0xF;

struct Item {
  std::uint8_t type = 0;
  std::uint8_t tag = 0;
  std::uint8_t size = 0;  // data bytes: 0, 1, 2 or 4
  std::uint32_t udata = 0;
  std::int32_t sdata = 0;
};

struct Globals {
  std::uint16_t usage_page = 0;
  std::int64_t logical_min = 0;
  std::int64_t logical_max = 0;
  std::int64_t physical_min = 0;
  std::int64_t physical_max = 0;
  std::uint32_t unit = 0;
  std::int32_t unit_exponent = 0;
  std::uint32_t report_size = 0;
  std::uint32_t report_count = 0;
  std::uint8_t report_id = 0;
};

struct Locals {
  std::vector<std::uint32_t> usages;
  std::vector<std::uint8_t> usage_sizes;  // data bytes of the item that declared each usage
  std::optional<std::uint32_t> usage_min;
  std::optional<std::uint32_t> usage_max;
  std::uint8_t range_size = 0;
  bool delimiter_open = false;
  int delimiter_sets = 0;  // sets closed so far; only the first set's usages count
};

std::string_view type_name(ReportType t) {
  switch (t) {
    case ReportType::input: return "Input";
    case ReportType::output: return "Output";
    case ReportType::feature: return "Feature";
  }
  return "?";
}

class Parser {
 public:
  Parser(std::span<const std::uint8_t> bytes, const ParseLimits& limits)
      : bytes_(bytes), limits_(limits) {}

  ParseResult run() {
    std::size_t pos = 0;
    while (pos < bytes_.size()) {
      offset_ = pos;
      Item item;
      std::size_t next = 0;
      if (!fetch(pos, item, next)) return failure();
      if (!handle(item)) return failure();
      pos = next;
    }
    if (!stack_.empty()) {
      offset_ = out_.collections[static_cast<std::size_t>(stack_.back())].offset;
      return fail_with(text::cat("unbalanced collections: ", stack_.size(),
                                 " still open at end of descriptor (innermost opened at offset ",
                                 offset_, ")"));
    }
    if (locals_.delimiter_open)
      return fail_with(
          text::cat("delimiter opened at offset ", delimiter_offset_, " never closed"));
    ParseResult result;
    result.descriptor = std::move(out_);
    return result;
  }

 private:
  ParseResult failure() {
    ParseResult r;
    r.error_offset = offset_;
    r.error = std::move(error_);
    return r;
  }
  ParseResult fail_with(std::string message) {
    error_ = std::move(message);
    return failure();
  }
  bool fail(const std::string& message) {
    error_ = text::cat(item_name_, " at offset ", offset_, ": ", message);
    return false;
  }

  bool fetch(std::size_t pos, Item& item, std::size_t& next) {
    const std::uint8_t prefix = bytes_[pos];
    item.type = static_cast<std::uint8_t>((prefix >> 2) & 0x3);
    item.tag = static_cast<std::uint8_t>(prefix >> 4);
    item_name_ = text::cat("item ", text::hex(prefix));
    if (item.tag == kLongItemTag) {
      error_ = text::cat("long item (prefix ", text::hex(prefix), ") at offset ", pos,
                         ": long items are not supported");
      return false;
    }
    static constexpr std::uint8_t kSizes[4] = {0, 1, 2, 4};
    item.size = kSizes[prefix & 0x3];
    if (bytes_.size() - pos - 1 < item.size) {
      error_ = text::cat("item ", text::hex(prefix), " at offset ", pos, " needs ", item.size,
                         " data bytes, the descriptor has ", bytes_.size() - pos - 1, " left");
      return false;
    }
    std::uint32_t u = 0;
    for (std::uint8_t i = 0; i < item.size; ++i)
      u |= static_cast<std::uint32_t>(bytes_[pos + 1 + i]) << (8U * i);
    item.udata = u;
    switch (item.size) {
      case 1: item.sdata = static_cast<std::int32_t>(u ^ 0x80U) - 0x80; break;  // sign-extended
      case 2: item.sdata = static_cast<std::int16_t>(u); break;
      case 4: item.sdata = static_cast<std::int32_t>(u); break;
      default: item.sdata = 0; break;
    }
    next = pos + 1 + item.size;
    return true;
  }

  bool handle(const Item& item) {
    switch (item.type) {
      case kMain: return main_item(item);
      case kGlobal: return global_item(item);
      case kLocal: return local_item(item);
      default:
        // Linux skips reserved items; so do we, but keep count.
        ++out_.ignored_items;
        return true;
    }
  }

  // ---- global items ----
  bool global_item(const Item& item) {
    switch (item.tag) {
      case kUsagePage:
        item_name_ = "Usage Page";
        if (item.udata > 0xFFFF)
          return fail(text::cat("page ", text::hex(item.udata, 1), " does not fit in 16 bits"));
        g_.usage_page = static_cast<std::uint16_t>(item.udata);
        return true;
      case kLogicalMin: g_.logical_min = item.sdata; return true;
      case kLogicalMax:
        // Linux: the maximum is signed only when the minimum is negative.
        g_.logical_max = g_.logical_min < 0 ? std::int64_t{item.sdata} : std::int64_t{item.udata};
        return true;
      case kPhysicalMin: g_.physical_min = item.sdata; return true;
      case kPhysicalMax:
        g_.physical_max = g_.physical_min < 0 ? std::int64_t{item.sdata} : std::int64_t{item.udata};
        return true;
      case kUnitExponent: {
        // A value that fits in 4 bits is a two's-complement nibble (0xE = -2).
        const auto raw = static_cast<std::uint32_t>(item.sdata);
        g_.unit_exponent =
            (raw & 0xFFFFFFF0U) == 0
                ? (raw >= 8 ? static_cast<std::int32_t>(raw) - 16 : static_cast<std::int32_t>(raw))
                : item.sdata;
        return true;
      }
      case kUnit: g_.unit = item.udata; return true;
      case kReportSize:
        item_name_ = "Report Size";
        if (item.udata > limits_.max_report_size_bits)
          return fail(
              text::cat(item.udata, " bits exceeds the limit of ", limits_.max_report_size_bits));
        g_.report_size = item.udata;
        return true;
      case kReportCount:
        item_name_ = "Report Count";
        if (item.udata > limits_.max_report_count)
          return fail(text::cat(item.udata, " exceeds the limit of ", limits_.max_report_count));
        g_.report_count = item.udata;
        return true;
      case kReportId:
        item_name_ = "Report ID";
        if (item.udata == 0) return fail("report id 0 is invalid");
        if (item.udata > 0xFF)
          return fail(text::cat("report id ", item.udata, " does not fit in 8 bits"));
        if (!unnumbered_fields_.empty())
          return fail(text::cat(
              "the main item at offset ", unnumbered_fields_.front(),
              " was declared before any Report ID; a descriptor is either numbered or not"));
        g_.report_id = static_cast<std::uint8_t>(item.udata);
        out_.numbered = true;
        return true;
      case kPush:
        item_name_ = "Push";
        if (push_stack_.size() >= limits_.max_push_depth)
          return fail(text::cat("push depth exceeds ", limits_.max_push_depth));
        push_stack_.push_back(g_);
        return true;
      case kPop:
        item_name_ = "Pop";
        if (push_stack_.empty()) return fail("Pop without a matching Push");
        g_ = push_stack_.back();
        push_stack_.pop_back();
        return true;
      default: return fail(text::cat("unknown global item tag ", text::hex(item.tag, 1)));
    }
  }

  // ---- local items ----
  std::uint32_t extend(std::uint32_t data, std::uint8_t size) const {
    // A 4-byte usage carries its own page; shorter ones take the current page.
    return size == 4 ? data : (static_cast<std::uint32_t>(g_.usage_page) << 16) | (data & 0xFFFFU);
  }

  bool in_ignored_delimiter_set() const {
    return locals_.delimiter_open && locals_.delimiter_sets > 0;
  }

  bool add_usage(std::uint32_t u, std::uint8_t size) {
    if (locals_.usages.size() >= limits_.max_usages_per_item)
      return fail(
          text::cat("more than ", limits_.max_usages_per_item, " usages before one main item"));
    locals_.usages.push_back(u);
    locals_.usage_sizes.push_back(size);
    return true;
  }

  bool expand_range() {
    const std::uint32_t lo = *locals_.usage_min;
    std::uint32_t hi = *locals_.usage_max;
    locals_.usage_min.reset();
    locals_.usage_max.reset();
    if ((lo >> 16) != (hi >> 16))
      return fail(text::cat("usage range ", text::hex(lo, 8), "..", text::hex(hi, 8),
                            " spans two usage pages"));
    if (hi < lo)
      return fail(
          text::cat("Usage Maximum ", text::hex(hi, 8), " below Usage Minimum ", text::hex(lo, 8)));
    const std::size_t room =
        limits_.max_usages_per_item -
        std::min<std::size_t>(locals_.usages.size(), limits_.max_usages_per_item);
    if (std::uint64_t{hi} - lo + 1U > room) {
      // Linux cuts the range at the usage limit and goes on; an item with
      // no room left at all is an error there too.
      if (room == 0)
        return fail(text::cat("no room for usage range ", text::hex(lo, 8), "..", text::hex(hi, 8),
                              ": ", limits_.max_usages_per_item,
                              " usages before one main item already"));
      const auto cut = static_cast<std::uint32_t>(lo + (room - 1U));
      out_.warnings.push_back(
          {offset_, text::cat("Usage Maximum: usage range ", text::hex(lo, 8), "..",
                              text::hex(hi, 8), " of ", std::uint64_t{hi} - lo + 1,
                              " usages exceeds the limit of ", limits_.max_usages_per_item,
                              "; cut at ", text::hex(cut, 8), " as Linux does")});
      hi = cut;
    }
    for (std::uint32_t u = lo;; ++u) {
      locals_.usages.push_back(u);
      locals_.usage_sizes.push_back(locals_.range_size);
      if (u == hi) break;
    }
    return true;
  }

  bool local_item(const Item& item) {
    switch (item.tag) {
      case kUsage:
        item_name_ = "Usage";
        if (in_ignored_delimiter_set())
          return true;  // alternative usages: the first set is preferred
        return add_usage(extend(item.udata, item.size), item.size);
      case kUsageMin:
        item_name_ = "Usage Minimum";
        if (in_ignored_delimiter_set()) return true;
        locals_.usage_min = extend(item.udata, item.size);
        locals_.range_size = item.size;
        return locals_.usage_max ? expand_range() : true;
      case kUsageMax:
        item_name_ = "Usage Maximum";
        if (in_ignored_delimiter_set()) return true;
        locals_.usage_max = extend(item.udata, item.size);
        if (!locals_.usage_min) locals_.range_size = item.size;
        return locals_.usage_min ? expand_range() : true;
      case kDelimiter:
        item_name_ = "Delimiter";
        if (item.udata == 1) {
          if (locals_.delimiter_open) return fail("nested delimiter");
          locals_.delimiter_open = true;
          delimiter_offset_ = offset_;
          return true;
        }
        if (item.udata == 0) {
          if (!locals_.delimiter_open) return fail("close delimiter without an open one");
          locals_.delimiter_open = false;
          ++locals_.delimiter_sets;
          return true;
        }
        return fail(
            text::cat("delimiter value ", item.udata, " is neither 0 (close) nor 1 (open)"));
      case kDesignatorIndex:
      case kDesignatorMin:
      case kDesignatorMax:
      case kStringIndex:
      case kStringMin:
      case kStringMax:
        return true;  // physical descriptors and strings: parsed, not needed by any codec
      default:
        ++out_.ignored_items;  // reserved local tag, skipped as Linux does
        return true;
    }
  }

  // ---- main items ----
  void complete_usages() {
    // HID 1.11 §6.2.2.8: the page in force at the main item applies to the
    // 1/2-byte usages declared since the last Usage Page (Linux does the
    // same, walking back until a usage already carries that page).
    const std::uint32_t page = g_.usage_page;
    for (std::size_t i = locals_.usages.size(); i-- > 0;) {
      if (locals_.usage_sizes[i] == 4) continue;
      if ((locals_.usages[i] >> 16) == page) break;
      locals_.usages[i] = (page << 16) | (locals_.usages[i] & 0xFFFFU);
    }
  }

  bool main_item(const Item& item) {
    bool ok = true;
    switch (item.tag) {
      case kInput:
        item_name_ = "Input";
        ok = add_field(ReportType::input, item);
        break;
      case kOutput:
        item_name_ = "Output";
        ok = add_field(ReportType::output, item);
        break;
      case kFeature:
        item_name_ = "Feature";
        ok = add_field(ReportType::feature, item);
        break;
      case kCollection:
        item_name_ = "Collection";
        ok = open_collection(item);
        break;
      case kEndCollection:
        item_name_ = "End Collection";
        if (stack_.empty()) return fail("End Collection without an open collection");
        stack_.pop_back();
        break;
      default:
        ++out_.ignored_items;  // reserved main tag, skipped as Linux does
        break;
    }
    if (!ok) return false;
    if (locals_.delimiter_open) return fail("main item inside an open delimiter");
    locals_ = Locals{};
    return true;
  }

  bool open_collection(const Item& item) {
    if (item.udata > 0xFF)
      return fail(
          text::cat("collection type ", text::hex(item.udata, 1), " does not fit in 8 bits"));
    if (stack_.size() >= limits_.max_collection_depth)
      return fail(text::cat("collection nesting deeper than ", limits_.max_collection_depth));
    complete_usages();
    Collection c;
    c.type = static_cast<std::uint8_t>(item.udata);
    c.usage = locals_.usages.empty() ? 0 : locals_.usages.front();
    c.parent = stack_.empty() ? -1 : stack_.back();
    c.offset = offset_;
    out_.collections.push_back(c);
    stack_.push_back(static_cast<int>(out_.collections.size() - 1));
    return true;
  }

  bool add_field(ReportType type, const Item& item) {
    if (locals_.delimiter_open) return fail("main item inside an open delimiter");
    if (g_.report_id == 0 && out_.numbered)
      return fail("main item without a Report ID in a numbered descriptor (after Pop?)");
    complete_usages();
    Report* report = nullptr;
    for (Report& r : out_.reports) {
      if (r.type == type && r.id == g_.report_id) report = &r;
    }
    const std::uint64_t bits = std::uint64_t{g_.report_size} * g_.report_count;
    const std::uint64_t start = report != nullptr ? report->bit_length : 0;
    if (start + bits > std::uint64_t{limits_.max_report_bytes} * 8U)
      return fail(text::cat(type_name(type), " report ", g_.report_id, " grows to ", start + bits,
                            " bits, beyond the limit of ", limits_.max_report_bytes, " bytes"));
    if (bits == 0) return true;  // Linux adds no field for a zero count or size
    if (out_.fields.size() >= limits_.max_fields)
      return fail(text::cat("more than ", limits_.max_fields, " fields"));
    if (report == nullptr) {
      out_.reports.push_back(Report{type, g_.report_id, 0, {}});
      report = &out_.reports.back();
    }
    if (locals_.usages.size() > limits_.max_total_usages - total_usages_)
      return fail(
          text::cat("more than ", limits_.max_total_usages, " usages over the whole descriptor"));
    total_usages_ += locals_.usages.size();
    if (!out_.numbered) unnumbered_fields_.push_back(offset_);
    Field f;
    f.type = type;
    f.report_id = g_.report_id;
    f.bit_offset = report->bit_length;
    f.size = g_.report_size;
    f.count = g_.report_count;
    f.flags = item.udata;
    f.usages = std::move(locals_.usages);
    f.logical_min = g_.logical_min;
    f.logical_max = g_.logical_max;
    f.physical_min = g_.physical_min;
    f.physical_max = g_.physical_max;
    f.unit = g_.unit;
    f.unit_exponent = g_.unit_exponent;
    f.collection_path = stack_;
    f.offset = offset_;
    report->bit_length = static_cast<std::uint32_t>(start + bits);
    report->fields.push_back(out_.fields.size());
    out_.fields.push_back(std::move(f));
    return true;
  }

  std::span<const std::uint8_t> bytes_;
  ParseLimits limits_;
  ReportDescriptor out_;
  Globals g_;
  Locals locals_;
  std::vector<Globals> push_stack_;
  std::vector<int> stack_;
  std::vector<std::size_t> unnumbered_fields_;
  std::size_t total_usages_ = 0;
  std::size_t offset_ = 0;
  std::size_t delimiter_offset_ = 0;
  std::string item_name_;
  std::string error_;
};

}  // namespace

ParseResult parse_report_descriptor(std::span<const std::uint8_t> bytes,
                                    const ParseLimits& limits) {
  return Parser(bytes, limits).run();
}

}  // namespace demtrack::hid
