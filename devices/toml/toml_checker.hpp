// Strict, error-collecting reading of one TOML file: the one reader behind
// device profiles (devices/profiles/device_profile.cpp), the user's calibration
// file (devices/pipeline/calibration_file.cpp) and demtrackd's configuration
// (daemon/config/config_*.cpp), so all three report problems in one house style:
//
//   file:line:column: key 'match.vid': expected an integer 0..65535 (0xffff), found 70000
//
// Every read names its dotted key path ("xbus.output[2].rate_hz"); wrong
// types, out-of-range values, missing required keys and unknown keys are
// recorded as TomlError with the position of the offending node (of the
// enclosing table for a missing key). Errors are collected, never thrown,
// so one pass reports all of them; a getter that recorded an error gives
// nullopt (or nullptr), so callers simply skip what they could not read.
//
// The messages (pinned by the tests of all three readers):
//   missing                 "missing; expected <what>"
//   unknown key             "unknown key; expected one of: a, b, c"
//   wrong type              "expected <what>, found <type>"  (<type>: "a string", "an integer",
//   ...) out of range            "expected an integer 0..255, found 300", "expected a
//   number 1..1000,
//                           found 1001", "expected a finite number, found nan"
//   not one of the choices  "'xbux' is not valid; expected one of: 5dt-ultra, hid-sensor, ..."
//   empty name              "expected <what>, found an empty string"
//   TOML syntax             "TOML syntax: <toml++'s description>" (no key)
//
// This header includes toml++, so only the readers' sources include it;
// TomlError (devices/toml/toml_error.hpp) is what their public headers expose.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "devices/toml/toml_error.hpp"

namespace demtrack {

/// How an integer range reads in messages.
enum class RangeStyle : std::uint8_t {
  decimal,   ///< "0..255"
  with_hex,  ///< "0..65535 (0xffff)": for USB and CAN ids, which people write in hex
};

/// Reads values out of the tables of one file, recording an error for every problem.
///
/// Table getters take the table, the table's own dotted path ("" for the
/// root), the key and, for values, whether the key is required: an absent
/// optional key gives nullopt without an error. Value getters on a single
/// node (`*_value`, for array elements) take the node's full key path.
class TomlChecker {
 public:
  /// `file` names the file in every error.
  explicit TomlChecker(std::string file) : file_(std::move(file)) {}

  const std::string& file() const { return file_; }

  /// Parses a whole document; a syntax error is recorded ("TOML syntax:
  /// ...", empty key, the position toml++ gives) and gives nullopt.
  std::optional<toml::table> parse(std::string_view text);

  // ------------------------------------------------------------- errors

  void error(const toml::source_region& at, std::string key, std::string message);
  /// An error concerning the whole file (line 0, column 0).
  void file_error(std::string key, std::string message);
  const std::vector<TomlError>& errors() const { return errors_; }
  /// The errors in file order (by line, then column; whole-file errors
  /// first; stable otherwise), moved out of the checker.
  std::vector<TomlError> take_sorted_errors();

  // ---------------------------------------------------------- structure

  /// Every key of `t` not in `allowed` is an error listing the allowed ones.
  void allow_keys(const toml::table& t, const std::string& path,
                  const std::vector<std::string_view>& allowed);
  /// t[key], or nullptr with "missing; expected <what>" recorded at `t`.
  const toml::node* required(const toml::table& t, const std::string& path, std::string_view key,
                             std::string_view what);
  /// A sub-table; nullptr when absent (or not a table: then an error).
  const toml::table* table(const toml::table& t, const std::string& path, std::string_view key);
  /// An array of tables ([[key]]), empty when absent. An element that is
  /// not a table is an error and stands as nullptr, so indices stay those
  /// of the file: element i's path is "path.key[i]".
  std::vector<const toml::table*> tables(const toml::table& t, const std::string& path,
                                         std::string_view key);

  // ------------------------------------------------- values of table keys

  std::optional<std::string> string(const toml::table& t, const std::string& path,
                                    std::string_view key, bool required);
  /// A string that must not be empty; `what` names it ("a slot name").
  std::optional<std::string> non_empty_string(const toml::table& t, const std::string& path,
                                              std::string_view key, bool required,
                                              std::string_view what);
  /// A string that must be one of `options`.
  std::optional<std::string> choice(const toml::table& t, const std::string& path,
                                    std::string_view key, bool required,
                                    const std::vector<std::string_view>& options);
  /// An integer within [lo, hi].
  std::optional<std::int64_t> integer(const toml::table& t, const std::string& path,
                                      std::string_view key, bool required, std::int64_t lo,
                                      std::int64_t hi, RangeStyle style = RangeStyle::decimal);
  /// A finite float, or an integer (read as a number: "height = 2").
  std::optional<double> number(const toml::table& t, const std::string& path, std::string_view key,
                               bool required);
  /// A float or an integer within [lo, hi]; NaN and infinities are errors.
  std::optional<double> number(const toml::table& t, const std::string& path, std::string_view key,
                               bool required, double lo, double hi);
  std::optional<bool> boolean(const toml::table& t, const std::string& path, std::string_view key,
                              bool required);
  /// An array of strings; nullopt when absent or when any element is wrong.
  std::optional<std::vector<std::string>> strings(const toml::table& t, const std::string& path,
                                                  std::string_view key, bool required);
  /// An array of strings each of which must be one of `options`.
  std::optional<std::vector<std::string>> choices(const toml::table& t, const std::string& path,
                                                  std::string_view key, bool required,
                                                  const std::vector<std::string_view>& options);

  // ------------------------------------- values of single nodes (elements)

  std::optional<std::string> string_value(const toml::node& n, const std::string& key);
  std::optional<std::string> choice_value(const toml::node& n, const std::string& key,
                                          const std::vector<std::string_view>& options);
  std::optional<std::int64_t> integer_value(const toml::node& n, const std::string& key,
                                            std::int64_t lo, std::int64_t hi,
                                            RangeStyle style = RangeStyle::decimal);
  /// A finite number (float or integer).
  std::optional<double> number_value(const toml::node& n, const std::string& key);
  /// A number within [lo, hi].
  std::optional<double> number_value(const toml::node& n, const std::string& key, double lo,
                                     double hi);
  std::optional<bool> boolean_value(const toml::node& n, const std::string& key);

  // -------------------------------------------------------------- paths

  /// "path.key", or "key" for the root (empty path).
  static std::string dotted(const std::string& path, std::string_view key);
  /// "path[i]".
  static std::string indexed(const std::string& path, std::size_t i);
  /// The source position of `key` in `t` (the value's), or of `t` itself.
  static const toml::source_region& where(const toml::table& t, std::string_view key);

 private:
  // t[key]; records "missing; expected <what>" when absent and required.
  const toml::node* get(const toml::table& t, const std::string& path, std::string_view key,
                        bool required, std::string_view what);
  // strings() and choices(); options == nullptr: any string.
  std::optional<std::vector<std::string>> string_array(
      const toml::table& t, const std::string& path, std::string_view key, bool required,
      const std::vector<std::string_view>* options);

  std::string file_;
  std::vector<TomlError> errors_;
};

/// "a table", "a string", "an integer", ... for messages.
std::string_view toml_type_name(const toml::node& n);
/// "a, b, c".
std::string join_names(const std::vector<std::string_view>& names);

/// The error of a file that cannot be read (devices/text_file.hpp gives
/// `why`): "path:0:0: cannot open file", "path:0:0: not a regular file (a directory)".
TomlError unreadable_file_error(const std::string& path, std::string why);

}  // namespace demtrack
