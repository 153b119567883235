#include "devices/dbc/dbc_parser.hpp"

#include <bitset>
#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "devices/text_file.hpp"

namespace demtrack::dbc {

std::string ParseError::to_string() const {
  std::string s;
  if (!file.empty()) s += file + ":";
  s += std::to_string(line) + ":" + std::to_string(column) + ": " + message;
  return s;
}

std::string_view to_string(WarningKind k) {
  switch (k) {
    case WarningKind::unknown_reference: return "unknown_reference";
    case WarningKind::missing_semicolon: return "missing_semicolon";
    case WarningKind::overlapping_signals: return "overlapping_signals";
  }
  return "unknown";
}

std::string ParseWarning::to_string() const {
  return std::to_string(line) + ":" + std::to_string(column) + ": warning: " + message;
}

std::size_t ParseResult::warning_count(WarningKind k) const {
  std::size_t n = 0;
  for (const auto& w : warnings) n += w.kind == k ? 1 : 0;
  return n;
}

namespace {

constexpr std::string_view kIndependentSignals = "VECTOR__INDEPENDENT_SIG_MSG";

// The statement keywords of DBC: a node list (BU_) ends at the first one.
bool is_keyword(std::string_view k) {
  static constexpr std::string_view kKeywords[] = {"VERSION",
                                                   "NS_",
                                                   "BS_",
                                                   "BU_",
                                                   "VAL_TABLE_",
                                                   "BO_",
                                                   "SG_",
                                                   "BO_TX_BU_",
                                                   "CM_",
                                                   "BA_DEF_",
                                                   "BA_DEF_DEF_",
                                                   "BA_",
                                                   "VAL_",
                                                   "SIG_VALTYPE_",
                                                   "SG_MUL_VAL_",
                                                   "EV_",
                                                   "ENVVAR_DATA_",
                                                   "SGTYPE_",
                                                   "SGTYPE_VAL_",
                                                   "SIG_GROUP_",
                                                   "SIG_TYPE_REF_",
                                                   "BA_DEF_SGTYPE_",
                                                   "BA_SGTYPE_",
                                                   "SIGTYPE_VALTYPE_",
                                                   "BA_DEF_REL_",
                                                   "BA_REL_",
                                                   "BA_DEF_DEF_REL_",
                                                   "BU_SG_REL_",
                                                   "BU_EV_REL_",
                                                   "BU_BO_REL_",
                                                   "CAT_DEF_",
                                                   "CAT_",
                                                   "FILTER",
                                                   "NS_DESC_",
                                                   "EV_DATA_"};
  for (const auto kw : kKeywords)
    if (kw == k) return true;
  return false;
}

enum class Tok : std::uint8_t { end, ident, number, string, punct };

struct Token {
  Tok kind = Tok::end;
  std::string_view text;  // for strings: without the quotes, escapes kept
  int line = 1;
  int column = 1;
};

// Thrown inside the parser only; parse() turns it into a ParseError.
struct Failure {
  int line;
  int column;
  std::string message;
};

class Lexer {
 public:
  explicit Lexer(std::string_view text) : text_(text) {}

  Token next() {
    skip_space_and_comments();
    Token t;
    t.line = line_;
    t.column = column_;
    if (pos_ >= text_.size()) return t;
    const char c = text_[pos_];
    const std::size_t start = pos_;
    if (is_ident_start(c)) {
      while (pos_ < text_.size() && is_ident_char(text_[pos_])) advance();
      t.kind = Tok::ident;
    } else if (is_digit(c) || (c == '.' && pos_ + 1 < text_.size() && is_digit(text_[pos_ + 1]))) {
      lex_number();
      t.kind = Tok::number;
    } else if (c == '"') {
      advance();
      const std::size_t body = pos_;
      while (pos_ < text_.size() && text_[pos_] != '"') {
        if (text_[pos_] == '\\' && pos_ + 1 < text_.size()) advance();
        advance();
      }
      if (pos_ >= text_.size()) throw Failure{t.line, t.column, "unterminated string"};
      t.kind = Tok::string;
      t.text = text_.substr(body, pos_ - body);
      advance();
      return t;
    } else if (std::string_view(":|@+-(),[];").find(c) != std::string_view::npos) {
      advance();
      t.kind = Tok::punct;
    } else {
      throw Failure{
          t.line, t.column,
          std::string("unexpected character '") +
              (static_cast<unsigned char>(c) >= 0x20 && static_cast<unsigned char>(c) < 0x7F
                   ? std::string(1, c)
                   : "\\x" + hex(static_cast<unsigned char>(c))) +
              "'"};
    }
    t.text = text_.substr(start, pos_ - start);
    return t;
  }

 private:
  static bool is_digit(char c) { return c >= '0' && c <= '9'; }
  static bool is_ident_start(char c) {
    return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
  }
  static bool is_ident_char(char c) { return is_ident_start(c) || is_digit(c); }
  static std::string hex(unsigned v) {
    static constexpr char kDigits[] = "0123456789abcdef";
    return {kDigits[(v >> 4) & 0xF], kDigits[v & 0xF]};
  }

  void advance() {
    if (text_[pos_] == '\n') {
      ++line_;
      column_ = 1;
    } else {
      ++column_;
    }
    ++pos_;
  }

  void lex_number() {
    if (text_[pos_] == '0' && pos_ + 1 < text_.size() &&
        (text_[pos_ + 1] == 'x' || text_[pos_ + 1] == 'X')) {
      advance();
      advance();
      while (pos_ < text_.size() && std::isxdigit(static_cast<unsigned char>(text_[pos_])))
        advance();
      return;
    }
    while (pos_ < text_.size() && is_digit(text_[pos_])) advance();
    if (pos_ < text_.size() && text_[pos_] == '.') {
      advance();
      while (pos_ < text_.size() && is_digit(text_[pos_])) advance();
    }
    if (pos_ < text_.size() && (text_[pos_] == 'e' || text_[pos_] == 'E')) {
      std::size_t k = pos_ + 1;
      if (k < text_.size() && (text_[k] == '+' || text_[k] == '-')) ++k;
      if (k < text_.size() && is_digit(text_[k])) {
        while (pos_ < k) advance();
        while (pos_ < text_.size() && is_digit(text_[pos_])) advance();
      }
    }
  }

  void skip_space_and_comments() {
    while (pos_ < text_.size()) {
      const char c = text_[pos_];
      if (c == ' ' || c == '\t' || c == '\r' || c == '\n') {
        advance();
      } else if (c == '/' && pos_ + 1 < text_.size() && text_[pos_ + 1] == '/') {
        while (pos_ < text_.size() && text_[pos_] != '\n') advance();
      } else {
        return;
      }
    }
  }

  std::string_view text_;
  std::size_t pos_ = 0;
  int line_ = 1;
  int column_ = 1;
};

class Parser {
 public:
  explicit Parser(std::string_view text) : lex_(text) { tok_ = lex_.next(); }

  Database run() {
    while (tok_.kind != Tok::end) statement();
    resolve();
    return std::move(db_);
  }
  std::vector<ParseWarning> take_warnings() { return std::move(warnings_); }

 private:
  void warn(WarningKind kind, int line, int column, std::string message) {
    warnings_.push_back({kind, line, column, std::move(message)});
  }
  [[noreturn]] void fail(const Token& at, std::string message) {
    throw Failure{at.line, at.column, std::move(message)};
  }
  [[noreturn]] void expected(std::string_view what) {
    fail(tok_, "expected " + std::string(what) + ", found " + describe(tok_));
  }
  static std::string describe(const Token& t) {
    switch (t.kind) {
      case Tok::end: return "end of file";
      case Tok::string: return "string \"" + std::string(t.text.substr(0, 40)) + "\"";
      default: return "'" + std::string(t.text.substr(0, 40)) + "'";
    }
  }

  Token take() {
    Token t = tok_;
    tok_ = lex_.next();
    return t;
  }
  bool is_punct(char c) const { return tok_.kind == Tok::punct && tok_.text[0] == c; }
  bool is_ident(std::string_view s) const { return tok_.kind == Tok::ident && tok_.text == s; }
  void expect_punct(char c) {
    if (!is_punct(c)) expected(std::string("'") + c + "'");
    take();
  }
  std::string ident(std::string_view what) {
    if (tok_.kind != Tok::ident) expected(what);
    return std::string(take().text);
  }
  std::string string_literal(std::string_view what) {
    if (tok_.kind != Tok::string) expected(what);
    std::string out;
    const auto raw = take().text;
    for (std::size_t i = 0; i < raw.size(); ++i) {
      if (raw[i] == '\\' && i + 1 < raw.size()) ++i;
      out += raw[i];
    }
    return out;
  }
  std::uint64_t unsigned_number(std::string_view what) {
    if (tok_.kind != Tok::number) expected(what);
    const Token t = take();
    std::uint64_t v = 0;
    std::string_view s = t.text;
    int base = 10;
    if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
      s.remove_prefix(2);
      base = 16;
    }
    const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v, base);
    if (ec != std::errc() || p != s.data() + s.size()) {
      fail(t, "expected " + std::string(what) + " (an unsigned integer), found '" +
                  std::string(t.text) + "'");
    }
    return v;
  }
  std::int64_t signed_number(std::string_view what) {
    bool negative = false;
    if (is_punct('-') || is_punct('+')) negative = take().text[0] == '-';
    const Token at = tok_;
    const std::uint64_t v = unsigned_number(what);
    if (v > (negative ? 0x8000000000000000ULL : 0x7FFFFFFFFFFFFFFFULL)) {
      fail(at, std::string(what) + " out of range");
    }
    return negative ? static_cast<std::int64_t>(0 - v) : static_cast<std::int64_t>(v);
  }
  double real_number(std::string_view what) {
    bool negative = false;
    if (is_punct('-') || is_punct('+')) negative = take().text[0] == '-';
    if (tok_.kind != Tok::number) expected(what);
    const Token t = take();
    double v = 0;
    if (t.text.size() > 2 && t.text[0] == '0' && (t.text[1] == 'x' || t.text[1] == 'X')) {
      std::uint64_t u = 0;
      const auto r = std::from_chars(t.text.data() + 2, t.text.data() + t.text.size(), u, 16);
      if (r.ec != std::errc()) fail(t, "bad hexadecimal number '" + std::string(t.text) + "'");
      v = static_cast<double>(u);
    } else {
      const auto [p, ec] = std::from_chars(t.text.data(), t.text.data() + t.text.size(), v);
      if (ec != std::errc() || p != t.text.data() + t.text.size() || !std::isfinite(v)) {
        fail(t, "expected " + std::string(what) + " (a finite number), found '" +
                    std::string(t.text) + "'");
      }
    }
    return negative ? -v : v;
  }
  unsigned small(std::string_view what, std::uint64_t max) {
    const Token at = tok_;
    const std::uint64_t v = unsigned_number(what);
    if (v > max)
      fail(at, std::string(what) + " " + std::to_string(v) + " exceeds " + std::to_string(max));
    return static_cast<unsigned>(v);
  }
  void skip_to_semicolon() {
    while (tok_.kind != Tok::end && !is_punct(';')) take();
    if (tok_.kind == Tok::end) expected("';'");
    take();
  }
  void skip_rest_of_line(int line) {
    while (tok_.kind != Tok::end && tok_.line == line) take();
  }

  void statement() {
    if (tok_.kind != Tok::ident) expected("a DBC keyword");
    const Token kw = take();
    const std::string_view k = kw.text;
    if (k == "VERSION") {
      db_.version = string_literal("version string");
    } else if (k == "NS_") {
      expect_punct(':');
      // The new-symbols list: indented identifiers up to the next statement.
      while (tok_.kind == Tok::ident && tok_.column > 1) take();
    } else if (k == "BS_") {
      expect_punct(':');
      skip_rest_of_line(kw.line);
    } else if (k == "BU_") {
      expect_punct(':');
      // Node names up to the next statement, also on following lines
      // (tools wrap long lists): a name is any identifier but a keyword.
      while (tok_.kind == Tok::ident && (tok_.line == kw.line || !is_keyword(tok_.text)))
        db_.nodes.emplace_back(take().text);
    } else if (k == "VAL_TABLE_") {
      const std::string name = ident("value table name");
      db_.value_tables[name] = value_descriptions();
    } else if (k == "BO_") {
      message(kw);
    } else if (k == "SG_") {
      if (db_.messages.empty()) fail(kw, "SG_ outside a message (no BO_ before it)");
      signal(kw);
    } else if (k == "CM_") {
      comment();
    } else if (k == "BA_DEF_") {
      attribute_definition();
    } else if (k == "BA_DEF_DEF_") {
      attribute_default();
    } else if (k == "BA_") {
      attribute_value();
    } else if (k == "VAL_") {
      value_statement();
    } else if (k == "SIG_VALTYPE_") {
      signal_value_type();
    } else if (k == "SG_MUL_VAL_") {
      extended_mux();
    } else if (k == "BO_TX_BU_" || k == "EV_" || k == "ENVVAR_DATA_" || k == "SGTYPE_" ||
               k == "SGTYPE_VAL_" || k == "SIG_GROUP_" || k == "SIG_TYPE_REF_" ||
               k == "BA_DEF_SGTYPE_" || k == "BA_SGTYPE_" || k == "SIGTYPE_VALTYPE_" ||
               k == "BA_DEF_REL_" || k == "BA_REL_" || k == "BA_DEF_DEF_REL_" ||
               k == "BU_SG_REL_" || k == "BU_EV_REL_" || k == "BU_BO_REL_" || k == "CAT_DEF_" ||
               k == "CAT_" || k == "FILTER" || k == "NS_DESC_" || k == "EV_DATA_") {
      skip_to_semicolon();
    } else {
      fail(kw, "unknown keyword '" + std::string(k) + "'");
    }
  }

  std::map<std::int64_t, std::string> value_descriptions() {
    std::map<std::int64_t, std::string> out;
    while (!is_punct(';')) {
      if (tok_.kind == Tok::end) {
        // cantools and the Vector tools take a last list cut at the end of
        // the file as complete.
        warn(WarningKind::missing_semicolon, tok_.line, tok_.column,
             "file ends inside a value list: ';' missing (list taken as complete)");
        return out;
      }
      const std::int64_t v = signed_number("value");
      out[v] = string_literal("value description string");
    }
    take();
    return out;
  }

  void message(const Token& kw) {
    Message m;
    m.line = kw.line;
    const Token id_tok = tok_;
    const std::uint64_t raw = unsigned_number("message id");
    if (raw > 0xFFFFFFFFULL) fail(id_tok, "message id exceeds 32 bits");
    m.extended = (raw & 0x80000000ULL) != 0;
    m.id = static_cast<std::uint32_t>(raw & 0x7FFFFFFFULL);
    m.name = ident("message name");
    // The placeholder holding signals of no message: no frame, and written
    // with id 0xC0000000 or (by some tools) 0x40000000; known by its name.
    const bool pseudo = m.name == kIndependentSignals;
    if (!pseudo && m.extended && m.id > 0x1FFFFFFFU) fail(id_tok, "extended id exceeds 29 bits");
    if (!pseudo && !m.extended && m.id > 0x7FFU) {
      fail(id_tok,
           "standard id " + std::to_string(m.id) + " exceeds 11 bits (set bit 31 for extended)");
    }
    expect_punct(':');
    m.size = small("message size", 64);
    m.sender = ident("sender node");
    for (const auto& other : db_.messages) {
      if (other.can_id() == m.can_id() && !pseudo)
        fail(id_tok, "duplicate message id " + std::to_string(raw));
      if (other.name == m.name) fail(id_tok, "duplicate message name '" + m.name + "'");
    }
    pseudo_.push_back(pseudo);
    db_.messages.push_back(std::move(m));
  }

  void signal(const Token& kw) {
    Signal s;
    s.line = kw.line;
    const Token name_tok = tok_;
    s.name = ident("signal name");
    if (tok_.kind == Tok::ident) {
      const Token mux = take();
      std::string_view t = mux.text;
      if (t == "M") {
        s.mux_role = MuxRole::multiplexer;
      } else if (t.size() >= 2 && t[0] == 'm') {
        bool both = t.back() == 'M';
        std::string_view digits = t.substr(1, t.size() - 1 - (both ? 1 : 0));
        std::uint64_t v = 0;
        const auto [p, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), v);
        if (digits.empty() || ec != std::errc() || p != digits.data() + digits.size()) {
          fail(mux,
               "bad multiplexer indicator '" + std::string(t) + "' (expected M, m<N> or m<N>M)");
        }
        s.mux_role = both ? MuxRole::both : MuxRole::multiplexed;
        s.mux_ranges.push_back({v, v});
      } else {
        fail(mux, "bad multiplexer indicator '" + std::string(t) + "' (expected M, m<N> or m<N>M)");
      }
    }
    expect_punct(':');
    const Token start_tok = tok_;
    s.start_bit = small("start bit", 511);
    expect_punct('|');
    const Token len_tok = tok_;
    s.length = small("signal length", 64);
    if (s.length == 0) fail(len_tok, "signal length must be 1..64");
    expect_punct('@');
    const Token order = tok_;
    const unsigned o = small("byte order (0 or 1)", 1);
    s.order = o == 1 ? ByteOrder::little_endian : ByteOrder::big_endian;
    (void)order;
    if (is_punct('+')) {
      take();
    } else if (is_punct('-')) {
      take();
      s.is_signed = true;
    } else {
      expected("'+' (unsigned) or '-' (signed)");
    }
    expect_punct('(');
    s.factor = real_number("factor");
    expect_punct(',');
    s.offset = real_number("offset");
    expect_punct(')');
    expect_punct('[');
    s.minimum = real_number("minimum");
    expect_punct('|');
    s.maximum = real_number("maximum");
    expect_punct(']');
    s.unit = string_literal("unit string");
    s.receivers.push_back(ident("receiver node"));
    while (is_punct(',')) {
      take();
      s.receivers.push_back(ident("receiver node"));
    }
    auto& m = db_.messages.back();
    if (s.factor == 0.0) fail(name_tok, "signal '" + s.name + "' has factor 0");
    if (!fits(s, m.size) && !pseudo_.back()) {
      fail(start_tok,
           "signal '" + s.name + "' (start " + std::to_string(s.start_bit) + ", length " +
               std::to_string(s.length) + ", " + (s.order == ByteOrder::big_endian ? "@0" : "@1") +
               ") does not fit message '" + m.name + "' of " + std::to_string(m.size) + " bytes");
    }
    if (m.find_signal(s.name) != nullptr) {
      fail(name_tok, "duplicate signal '" + s.name + "' in message '" + m.name + "'");
    }
    m.signals.push_back(std::move(s));
  }

  static bool fits(const Signal& s, unsigned size) {
    const unsigned bits = size * 8;
    if (s.order == ByteOrder::little_endian) return s.start_bit + s.length <= bits;
    const unsigned msb0 = 8 * (s.start_bit / 8) + 7 - s.start_bit % 8;
    return msb0 + s.length <= bits;
  }

  // References to messages and signals: cantools and the Vector tools
  // drop a statement naming one that does not exist, so do we (warned).
  Message* message_ref(const Token& at, std::uint64_t raw, std::string_view statement) {
    for (std::size_t i = 0; i < db_.messages.size(); ++i) {
      Message& m = db_.messages[i];
      if ((m.extended ? (m.id | 0x80000000ULL) : m.id) == raw) return &m;
      // The placeholder is referred to with or without the extended flag.
      if (pseudo_[i] && (raw & 0x7FFFFFFFULL) == m.id) return &m;
    }
    warn(WarningKind::unknown_reference, at.line, at.column,
         std::string(statement) + " names message id " + std::to_string(raw) +
             ", which is not defined; statement ignored");
    return nullptr;
  }
  Signal* signal_ref(const Token& at, Message* m, const std::string& name,
                     std::string_view statement) {
    if (m == nullptr) return nullptr;  // already warned
    const int i = m->signal_index(name);
    if (i >= 0) return &m->signals[static_cast<std::size_t>(i)];
    warn(WarningKind::unknown_reference, at.line, at.column,
         std::string(statement) + " names signal '" + name + "', which message '" + m->name +
             "' does not have; statement ignored");
    return nullptr;
  }

  void comment() {
    if (tok_.kind == Tok::string) {
      db_.comment = string_literal("comment");
    } else {
      const Token what = take();
      if (what.kind != Tok::ident) fail(what, "expected BU_, BO_, SG_, EV_ or a string after CM_");
      if (what.text == "BU_") {
        const std::string node = ident("node name");
        db_.node_comments[node] = string_literal("comment");
      } else if (what.text == "BO_") {
        const Token at = tok_;
        Message* m = message_ref(at, unsigned_number("message id"), "CM_ BO_");
        std::string text = string_literal("comment");
        if (m != nullptr) m->comment = std::move(text);
      } else if (what.text == "SG_") {
        const Token at = tok_;
        Message* m = message_ref(at, unsigned_number("message id"), "CM_ SG_");
        const Token sat = tok_;
        Signal* s = signal_ref(sat, m, ident("signal name"), "CM_ SG_");
        std::string text = string_literal("comment");
        if (s != nullptr) s->comment = std::move(text);
      } else if (what.text == "EV_") {
        ident("environment variable name");
        string_literal("comment");
      } else {
        fail(what, "expected BU_, BO_, SG_, EV_ or a string after CM_");
      }
    }
    expect_punct(';');
  }

  void attribute_definition() {
    AttributeDefinition d;
    if (tok_.kind == Tok::ident) {
      const Token o = take();
      if (o.text == "BU_")
        d.object = AttributeObject::node;
      else if (o.text == "BO_")
        d.object = AttributeObject::message;
      else if (o.text == "SG_")
        d.object = AttributeObject::signal;
      else if (o.text == "EV_")
        d.object = AttributeObject::env_var;
      else
        fail(o, "expected BU_, BO_, SG_, EV_ or the attribute name string");
    }
    const Token name_tok = tok_;
    d.name = string_literal("attribute name string");
    const Token type = tok_;
    const std::string t = ident("attribute type (INT, HEX, FLOAT, STRING, ENUM)");
    if (t == "INT" || t == "HEX" || t == "FLOAT") {
      d.kind = t == "INT"   ? AttributeKind::integer
               : t == "HEX" ? AttributeKind::hex
                            : AttributeKind::floating;
      d.minimum = real_number("attribute minimum");
      d.maximum = real_number("attribute maximum");
    } else if (t == "STRING") {
      d.kind = AttributeKind::string;
    } else if (t == "ENUM") {
      d.kind = AttributeKind::enumeration;
      if (tok_.kind == Tok::string) {
        d.enum_values.push_back(string_literal("enum value"));
        while (is_punct(',')) {
          take();
          d.enum_values.push_back(string_literal("enum value"));
        }
      }
    } else {
      fail(type, "unknown attribute type '" + t + "' (expected INT, HEX, FLOAT, STRING or ENUM)");
    }
    expect_punct(';');
    if (db_.find_attribute(d.name) != nullptr)
      fail(name_tok, "duplicate attribute definition '" + d.name + "'");
    db_.attribute_definitions.push_back(std::move(d));
  }

  AttributeValue attribute_literal(const AttributeDefinition& d) {
    const Token at = tok_;
    switch (d.kind) {
      case AttributeKind::string: return string_literal("string attribute value");
      case AttributeKind::enumeration: {
        if (tok_.kind == Tok::string) return string_literal("enum attribute value");
        const std::int64_t i = signed_number("enum index");
        if (i < 0 || static_cast<std::size_t>(i) >= d.enum_values.size()) {
          fail(at,
               "enum index " + std::to_string(i) + " out of range for attribute '" + d.name + "'");
        }
        return i;
      }
      case AttributeKind::floating: return real_number("attribute value");
      case AttributeKind::integer:
      case AttributeKind::hex: {
        const double v = real_number("attribute value");
        if (v != std::floor(v) || std::abs(v) > 9.0e15) {
          fail(at, "attribute '" + d.name + "' is an integer, found " + std::string(at.text));
        }
        if ((d.minimum != 0 || d.maximum != 0) && (v < d.minimum || v > d.maximum)) {
          fail(at, "attribute '" + d.name + "' value " + std::string(at.text) + " outside [" +
                       number_text(d.minimum) + ", " + number_text(d.maximum) + "]");
        }
        return static_cast<std::int64_t>(v);
      }
    }
    return std::int64_t{0};
  }
  static std::string number_text(double v) {
    std::ostringstream os;
    os << v;
    return os.str();
  }

  void attribute_default() {
    const Token at = tok_;
    const std::string name = string_literal("attribute name string");
    auto* d = const_cast<AttributeDefinition*>(db_.find_attribute(name));
    if (d == nullptr) fail(at, "BA_DEF_DEF_ for undefined attribute '" + name + "'");
    d->default_value = attribute_literal(*d);
    expect_punct(';');
  }

  void attribute_value() {
    const Token at = tok_;
    const std::string name = string_literal("attribute name string");
    const AttributeDefinition* d = db_.find_attribute(name);
    if (d == nullptr) fail(at, "BA_ for undefined attribute '" + name + "'");
    std::map<std::string, AttributeValue>* target = &db_.attributes;
    std::map<std::string, AttributeValue> dropped;  // for a reference to nothing
    AttributeObject object = AttributeObject::network;
    if (tok_.kind == Tok::ident) {
      const Token o = take();
      if (o.text == "BU_") {
        object = AttributeObject::node;
        ident("node name");
        target = &node_attributes_;
      } else if (o.text == "BO_") {
        object = AttributeObject::message;
        const Token mat = tok_;
        Message* m = message_ref(mat, unsigned_number("message id"), "BA_ BO_");
        target = m != nullptr ? &m->attributes : &dropped;
      } else if (o.text == "SG_") {
        object = AttributeObject::signal;
        const Token mat = tok_;
        Message* m = message_ref(mat, unsigned_number("message id"), "BA_ SG_");
        const Token sat = tok_;
        Signal* s = signal_ref(sat, m, ident("signal name"), "BA_ SG_");
        target = s != nullptr ? &s->attributes : &dropped;
      } else if (o.text == "EV_") {
        object = AttributeObject::env_var;
        ident("environment variable name");
        target = &node_attributes_;
      } else {
        fail(o, "expected BU_, BO_, SG_, EV_ or a value after the attribute name");
      }
    }
    if (object != d->object)
      fail(at, "attribute '" + name + "' is not defined for this kind of object");
    (*target)[name] = attribute_literal(*d);
    expect_punct(';');
  }

  void value_statement() {
    if (tok_.kind != Tok::number) {  // VAL_ for an environment variable
      skip_to_semicolon();
      return;
    }
    const Token at = tok_;
    Message* m = message_ref(at, unsigned_number("message id"), "VAL_");
    const Token sat = tok_;
    Signal* s = signal_ref(sat, m, ident("signal name"), "VAL_");
    auto values = value_descriptions();
    if (s != nullptr) s->value_descriptions = std::move(values);
  }

  void signal_value_type() {
    const Token at = tok_;
    Message* m = message_ref(at, unsigned_number("message id"), "SIG_VALTYPE_");
    const Token sat = tok_;
    Signal* found = signal_ref(sat, m, ident("signal name"), "SIG_VALTYPE_");
    if (is_punct(':')) take();
    const Token vt = tok_;
    const unsigned v = small("signal value type (0, 1 or 2)", 2);
    if (found == nullptr) {
      expect_punct(';');
      return;
    }
    Signal& s = *found;
    s.value_type = v == 1 ? ValueType::float32 : v == 2 ? ValueType::float64 : ValueType::integer;
    const unsigned need = v == 1 ? 32 : 64;
    if (v != 0 && s.length != need) {
      fail(vt, "signal '" + s.name + "' is " + std::to_string(s.length) + " bits; a " +
                   (v == 1 ? "float32" : "double") + " needs " + std::to_string(need));
    }
    expect_punct(';');
  }

  void extended_mux() {
    const Token at = tok_;
    Message* mp = message_ref(at, unsigned_number("message id"), "SG_MUL_VAL_");
    const Token sat = tok_;
    Signal* sp = signal_ref(sat, mp, ident("signal name"), "SG_MUL_VAL_");
    const Token mat = tok_;
    const std::string mux = ident("multiplexer signal name");
    if (sp != nullptr && signal_ref(mat, mp, mux, "SG_MUL_VAL_") == nullptr) sp = nullptr;
    if (sp == nullptr) {
      skip_to_semicolon();
      return;
    }
    Message& m = *mp;
    Signal& s = *sp;
    const int mi = m.signal_index(mux);
    const MuxRole r = m.signals[static_cast<std::size_t>(mi)].mux_role;
    if (r != MuxRole::multiplexer && r != MuxRole::both) {
      fail(mat, "signal '" + mux + "' is not a multiplexer (needs M or m<N>M)");
    }
    if (&m.signals[static_cast<std::size_t>(mi)] == &s)
      fail(mat, "signal '" + mux + "' cannot multiplex itself");
    std::vector<MuxRange> ranges;
    do {
      if (!ranges.empty()) take();  // ','
      const Token rt = tok_;
      const std::uint64_t lo = unsigned_number("range start");
      expect_punct('-');
      const std::uint64_t hi = unsigned_number("range end");
      if (hi < lo) fail(rt, "multiplexer range end is below its start");
      ranges.push_back({lo, hi});
    } while (is_punct(','));
    expect_punct(';');
    if (s.mux_role == MuxRole::none) s.mux_role = MuxRole::multiplexed;
    if (s.mux_role == MuxRole::multiplexer) s.mux_role = MuxRole::both;
    s.multiplexer = mi;
    s.mux_ranges = std::move(ranges);
  }

  void resolve() {
    for (std::size_t mi = 0; mi < db_.messages.size(); ++mi) {
      Message& m = db_.messages[mi];
      int simple_mux = -1;
      int mux_count = 0;
      for (std::size_t i = 0; i < m.signals.size(); ++i) {
        const MuxRole r = m.signals[i].mux_role;
        if (r == MuxRole::multiplexer) {
          ++mux_count;
          simple_mux = static_cast<int>(i);
        }
      }
      for (std::size_t i = 0; i < m.signals.size(); ++i) {
        Signal& s = m.signals[i];
        if ((s.mux_role == MuxRole::multiplexed || s.mux_role == MuxRole::both) &&
            s.multiplexer < 0) {
          // m<N> without SG_MUL_VAL_: selected by the message's one M signal.
          if (mux_count != 1) {
            throw Failure{s.line, 1,
                          "signal '" + s.name + "' is multiplexed (m<N>) but message '" + m.name +
                              "' has " + std::to_string(mux_count) +
                              " plain multiplexer (M) signals and no SG_MUL_VAL_ for it"};
          }
          s.multiplexer = simple_mux;
        }
        if ((s.mux_role == MuxRole::multiplexer || s.mux_role == MuxRole::both) &&
            s.value_type != ValueType::integer) {
          throw Failure{s.line, 1, "multiplexer signal '" + s.name + "' cannot be a float"};
        }
      }
      // Multiplexer chains must end (no cycles through SG_MUL_VAL_).
      for (std::size_t i = 0; i < m.signals.size(); ++i) {
        int k = m.signals[i].multiplexer;
        std::size_t steps = 0;
        while (k >= 0) {
          if (++steps > m.signals.size()) {
            throw Failure{m.signals[i].line, 1,
                          "multiplexer cycle through signal '" + m.signals[i].name + "'"};
          }
          k = m.signals[static_cast<std::size_t>(k)].multiplexer;
        }
      }
    }
    for (std::size_t mi = 0; mi < db_.messages.size(); ++mi)
      if (!pseudo_[mi]) check_overlaps(db_.messages[mi]);
    // Drop the VECTOR__INDEPENDENT_SIG_MSG pseudo message: it is no frame.
    std::vector<Message> kept;
    for (std::size_t i = 0; i < db_.messages.size(); ++i) {
      if (!pseudo_[i]) kept.push_back(std::move(db_.messages[i]));
    }
    db_.messages = std::move(kept);
  }

  // The message bits a signal covers (byte * 8 + bit, bit 0 the LSB).
  static std::bitset<512> covered(const Signal& s) {
    std::bitset<512> bits;
    unsigned b = s.start_bit;
    for (unsigned i = 0; i < s.length && b < 512; ++i) {
      bits.set(b);
      if (s.order == ByteOrder::little_endian) {
        ++b;
      } else {
        b = b % 8 == 0 ? b + 15 : b - 1;  // Motorola: MSB first, on to the next byte's bit 7
      }
    }
    return bits;
  }
  // Two signals are never present together when some multiplexer selects
  // them (or signals above them) with disjoint value ranges.
  static bool exclusive(const Message& m, std::size_t a, std::size_t b) {
    const auto disjoint = [](const std::vector<MuxRange>& x, const std::vector<MuxRange>& y) {
      for (const auto& rx : x)
        for (const auto& ry : y)
          if (rx.low <= ry.high && ry.low <= rx.high) return false;
      return true;
    };
    for (int i = static_cast<int>(a); m.signals[static_cast<std::size_t>(i)].multiplexer >= 0;
         i = m.signals[static_cast<std::size_t>(i)].multiplexer) {
      const Signal& sa = m.signals[static_cast<std::size_t>(i)];
      for (int j = static_cast<int>(b); m.signals[static_cast<std::size_t>(j)].multiplexer >= 0;
           j = m.signals[static_cast<std::size_t>(j)].multiplexer) {
        const Signal& sb = m.signals[static_cast<std::size_t>(j)];
        if (sa.multiplexer == sb.multiplexer && disjoint(sa.mux_ranges, sb.mux_ranges)) return true;
      }
    }
    return false;
  }
  void check_overlaps(const Message& m) {
    std::vector<std::bitset<512>> bits;
    bits.reserve(m.signals.size());
    for (const auto& s : m.signals) bits.push_back(covered(s));
    for (std::size_t b = 1; b < m.signals.size(); ++b) {
      for (std::size_t a = 0; a < b; ++a) {
        if ((bits[a] & bits[b]).none() || exclusive(m, a, b)) continue;
        warn(WarningKind::overlapping_signals, m.signals[b].line, 1,
             "signals '" + m.signals[b].name + "' and '" + m.signals[a].name + "' of message '" +
                 m.name +
                 "' share bits (cantools' strict mode refuses this); each is decoded "
                 "from its own bits");
        break;  // one warning per signal
      }
    }
  }

  Lexer lex_;
  Token tok_;
  std::vector<ParseWarning> warnings_;
  Database db_;
  std::vector<bool> pseudo_;
  std::map<std::string, AttributeValue> node_attributes_;
};

}  // namespace

ParseResult parse(std::string_view text) {
  ParseResult r;
  try {
    Parser p(text);
    r.database = p.run();
    r.warnings = p.take_warnings();
  } catch (const Failure& f) {
    r.error = ParseError{"", f.line, f.column, f.message};
  }
  return r;
}

ParseResult parse_file(const std::string& path) {
  std::string why;
  const auto text = read_text_file(path, kMaxDbcFileBytes, why);
  if (!text) {
    ParseResult r;
    r.error = ParseError{path, 0, 0, why};
    return r;
  }
  ParseResult r = parse(*text);
  if (r.error) r.error->file = path;
  return r;
}

}  // namespace demtrack::dbc
