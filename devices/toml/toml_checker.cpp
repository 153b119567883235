#include "devices/toml/toml_checker.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <tuple>

namespace demtrack {

namespace {

// "%g", with one spelling for NaN whatever its sign bit ("nan", "inf", "-inf").
std::string format_number(double v) {
  if (std::isnan(v)) return "nan";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string integer_range(std::int64_t lo, std::int64_t hi, RangeStyle style) {
  std::string s = std::to_string(lo) + ".." + std::to_string(hi);
  if (style == RangeStyle::with_hex) {
    char buf[32];
    std::snprintf(buf, sizeof buf, " (0x%llx)", static_cast<unsigned long long>(hi));
    s += buf;
  }
  return s;
}

std::string number_range(double lo, double hi) {
  return format_number(lo) + ".." + format_number(hi);
}

// The value of an integer or float node as a double; nullopt for other types.
std::optional<double> as_double(const toml::node& n) {
  if (n.is_floating_point()) return n.as_floating_point()->get();
  if (n.is_integer()) return static_cast<double>(n.as_integer()->get());
  return std::nullopt;
}

}  // namespace

std::string TomlError::to_string() const {
  std::string s = file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": ";
  if (!key.empty()) s += "key '" + key + "': ";
  return s + message;
}

std::string_view toml_type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::date:
    case toml::node_type::time:
    case toml::node_type::date_time: return "a date/time";
    default: return "nothing";
  }
}

std::string join_names(const std::vector<std::string_view>& names) {
  std::string s;
  for (const auto& x : names) s += (s.empty() ? "" : ", ") + std::string(x);
  return s;
}

TomlError unreadable_file_error(const std::string& path, std::string why) {
  return TomlError{path, 0, 0, "", std::move(why)};
}

// ---------------------------------------------------------------- errors

std::optional<toml::table> TomlChecker::parse(std::string_view text) {
  try {
    return toml::parse(text, file_);
  } catch (const toml::parse_error& e) {
    error(e.source(), "", "TOML syntax: " + std::string(e.description()));
    return std::nullopt;
  }
}

void TomlChecker::error(const toml::source_region& at, std::string key, std::string message) {
  errors_.push_back(TomlError{file_, static_cast<int>(at.begin.line),
                              static_cast<int>(at.begin.column), std::move(key),
                              std::move(message)});
}

void TomlChecker::file_error(std::string key, std::string message) {
  errors_.push_back(TomlError{file_, 0, 0, std::move(key), std::move(message)});
}

std::vector<TomlError> TomlChecker::take_sorted_errors() {
  std::stable_sort(errors_.begin(), errors_.end(), [](const TomlError& a, const TomlError& b) {
    return std::tie(a.line, a.column) < std::tie(b.line, b.column);
  });
  return std::move(errors_);
}

// ----------------------------------------------------------------- paths

std::string TomlChecker::dotted(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

std::string TomlChecker::indexed(const std::string& path, std::size_t i) {
  return path + "[" + std::to_string(i) + "]";
}

const toml::source_region& TomlChecker::where(const toml::table& t, std::string_view key) {
  const toml::node* n = t.get(key);
  return n != nullptr ? n->source() : t.source();
}

// ------------------------------------------------------------- structure

void TomlChecker::allow_keys(const toml::table& t, const std::string& path,
                             const std::vector<std::string_view>& allowed) {
  for (auto&& [k, v] : t) {
    if (std::find(allowed.begin(), allowed.end(), k.str()) == allowed.end()) {
      error(k.source(), dotted(path, k.str()),
            "unknown key; expected one of: " + join_names(allowed));
    }
  }
}

const toml::node* TomlChecker::get(const toml::table& t, const std::string& path,
                                   std::string_view key, bool required, std::string_view what) {
  const toml::node* n = t.get(key);
  if (n == nullptr && required) {
    error(t.source(), dotted(path, key), "missing; expected " + std::string(what));
  }
  return n;
}

const toml::node* TomlChecker::required(const toml::table& t, const std::string& path,
                                        std::string_view key, std::string_view what) {
  return get(t, path, key, true, what);
}

const toml::table* TomlChecker::table(const toml::table& t, const std::string& path,
                                      std::string_view key) {
  const toml::node* n = t.get(key);
  if (n == nullptr) return nullptr;
  if (!n->is_table()) {
    error(n->source(), dotted(path, key),
          "expected a table, found " + std::string(toml_type_name(*n)));
    return nullptr;
  }
  return n->as_table();
}

std::vector<const toml::table*> TomlChecker::tables(const toml::table& t, const std::string& path,
                                                    std::string_view key) {
  std::vector<const toml::table*> out;
  const toml::node* n = t.get(key);
  if (n == nullptr) return out;
  const std::string name = dotted(path, key);
  const toml::array* a = n->as_array();
  if (a == nullptr) {
    error(
        n->source(), name,
        "expected an array of tables ([[" + name + "]]), found " + std::string(toml_type_name(*n)));
    return out;
  }
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::node& e = *a->get(i);
    if (!e.is_table()) {
      error(e.source(), indexed(name, i),
            "expected a table, found " + std::string(toml_type_name(e)));
      out.push_back(nullptr);
      continue;
    }
    out.push_back(e.as_table());
  }
  return out;
}

// ---------------------------------------------------- values of one node

std::optional<std::string> TomlChecker::string_value(const toml::node& n, const std::string& key) {
  if (!n.is_string()) {
    error(n.source(), key, "expected a string, found " + std::string(toml_type_name(n)));
    return std::nullopt;
  }
  return n.as_string()->get();
}

std::optional<std::string> TomlChecker::choice_value(const toml::node& n, const std::string& key,
                                                     const std::vector<std::string_view>& options) {
  auto s = string_value(n, key);
  if (!s) return std::nullopt;
  if (std::find(options.begin(), options.end(), *s) == options.end()) {
    error(n.source(), key, "'" + *s + "' is not valid; expected one of: " + join_names(options));
    return std::nullopt;
  }
  return s;
}

std::optional<std::int64_t> TomlChecker::integer_value(const toml::node& n, const std::string& key,
                                                       std::int64_t lo, std::int64_t hi,
                                                       RangeStyle style) {
  const std::string expected = "expected an integer " + integer_range(lo, hi, style) + ", found ";
  if (!n.is_integer()) {
    error(n.source(), key, expected + std::string(toml_type_name(n)));
    return std::nullopt;
  }
  const std::int64_t v = n.as_integer()->get();
  if (v < lo || v > hi) {
    error(n.source(), key, expected + std::to_string(v));
    return std::nullopt;
  }
  return v;
}

std::optional<double> TomlChecker::number_value(const toml::node& n, const std::string& key) {
  const auto v = as_double(n);
  if (!v) {
    error(n.source(), key, "expected a number, found " + std::string(toml_type_name(n)));
    return std::nullopt;
  }
  if (!std::isfinite(*v)) {
    error(n.source(), key, "expected a finite number, found " + format_number(*v));
    return std::nullopt;
  }
  return v;
}

std::optional<double> TomlChecker::number_value(const toml::node& n, const std::string& key,
                                                double lo, double hi) {
  const std::string expected = "expected a number " + number_range(lo, hi) + ", found ";
  const auto v = as_double(n);
  if (!v) {
    error(n.source(), key, expected + std::string(toml_type_name(n)));
    return std::nullopt;
  }
  // NaN fails both comparisons, so test finiteness first.
  if (!std::isfinite(*v) || *v < lo || *v > hi) {
    error(n.source(), key, expected + format_number(*v));
    return std::nullopt;
  }
  return v;
}

std::optional<bool> TomlChecker::boolean_value(const toml::node& n, const std::string& key) {
  if (!n.is_boolean()) {
    error(n.source(), key, "expected true or false, found " + std::string(toml_type_name(n)));
    return std::nullopt;
  }
  return n.as_boolean()->get();
}

// -------------------------------------------------- values of table keys

std::optional<std::string> TomlChecker::string(const toml::table& t, const std::string& path,
                                               std::string_view key, bool required) {
  const toml::node* n = get(t, path, key, required, "a string");
  if (n == nullptr) return std::nullopt;
  return string_value(*n, dotted(path, key));
}

std::optional<std::string> TomlChecker::non_empty_string(const toml::table& t,
                                                         const std::string& path,
                                                         std::string_view key, bool required,
                                                         std::string_view what) {
  auto s = string(t, path, key, required);
  if (s && s->empty()) {
    error(t.get(key)->source(), dotted(path, key),
          "expected " + std::string(what) + ", found an empty string");
    return std::nullopt;
  }
  return s;
}

std::optional<std::string> TomlChecker::choice(const toml::table& t, const std::string& path,
                                               std::string_view key, bool required,
                                               const std::vector<std::string_view>& options) {
  const toml::node* n = get(t, path, key, required, "a string");
  if (n == nullptr) return std::nullopt;
  return choice_value(*n, dotted(path, key), options);
}

std::optional<std::int64_t> TomlChecker::integer(const toml::table& t, const std::string& path,
                                                 std::string_view key, bool required,
                                                 std::int64_t lo, std::int64_t hi,
                                                 RangeStyle style) {
  const toml::node* n = get(t, path, key, required, "an integer " + integer_range(lo, hi, style));
  if (n == nullptr) return std::nullopt;
  return integer_value(*n, dotted(path, key), lo, hi, style);
}

std::optional<double> TomlChecker::number(const toml::table& t, const std::string& path,
                                          std::string_view key, bool required) {
  const toml::node* n = get(t, path, key, required, "a number");
  if (n == nullptr) return std::nullopt;
  return number_value(*n, dotted(path, key));
}

std::optional<double> TomlChecker::number(const toml::table& t, const std::string& path,
                                          std::string_view key, bool required, double lo,
                                          double hi) {
  const toml::node* n = get(t, path, key, required, "a number " + number_range(lo, hi));
  if (n == nullptr) return std::nullopt;
  return number_value(*n, dotted(path, key), lo, hi);
}

std::optional<bool> TomlChecker::boolean(const toml::table& t, const std::string& path,
                                         std::string_view key, bool required) {
  const toml::node* n = get(t, path, key, required, "true or false");
  if (n == nullptr) return std::nullopt;
  return boolean_value(*n, dotted(path, key));
}

std::optional<std::vector<std::string>> TomlChecker::strings(const toml::table& t,
                                                             const std::string& path,
                                                             std::string_view key, bool required) {
  return string_array(t, path, key, required, nullptr);
}

std::optional<std::vector<std::string>> TomlChecker::choices(
    const toml::table& t, const std::string& path, std::string_view key, bool required,
    const std::vector<std::string_view>& options) {
  return string_array(t, path, key, required, &options);
}

std::optional<std::vector<std::string>> TomlChecker::string_array(
    const toml::table& t, const std::string& path, std::string_view key, bool required,
    const std::vector<std::string_view>* options) {
  const toml::node* n = get(t, path, key, required, "an array of strings");
  if (n == nullptr) return std::nullopt;
  const std::string name = dotted(path, key);
  const toml::array* a = n->as_array();
  if (a == nullptr) {
    error(n->source(), name,
          "expected an array of strings, found " + std::string(toml_type_name(*n)));
    return std::nullopt;
  }
  std::vector<std::string> out;
  bool ok = true;
  for (std::size_t i = 0; i < a->size(); ++i) {
    auto s = options == nullptr ? string_value(*a->get(i), indexed(name, i))
                                : choice_value(*a->get(i), indexed(name, i), *options);
    if (s) {
      out.push_back(std::move(*s));
    } else {
      ok = false;
    }
  }
  if (!ok) return std::nullopt;
  return out;
}

}  // namespace demtrack
