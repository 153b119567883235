// A small, strict CSV reader for the CLI's numeric input files: one header
// line, comma-separated fields, no quoting. Errors name the file, the line,
// the 1-based character column and the field, e.g.
//   "in.csv:12:31: column 'ay': 'x1' is not a number".
#pragma once

#include <cstddef>
#include <istream>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace demtrack::daemon {

/// A malformed input file; what() is the full "file:line:col: message".
class CsvError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One field of a row: its text and where it starts.
struct CsvField {
  std::string_view text;
  std::size_t column = 1;  ///< 1-based character column of the field's first character
};

class CsvReader {
 public:
  /// name is used in error messages only. Reads the header line at once;
  /// throws CsvError when the input is empty.
  CsvReader(std::istream& in, std::string name);

  const std::vector<std::string>& header() const { return header_; }
  /// Index of a header column, or nullopt.
  std::optional<std::size_t> find(std::string_view column) const;

  /// Next non-blank row; false at end of input. Throws CsvError when the row
  /// does not have as many fields as the header.
  bool next(std::vector<CsvField>& fields);

  /// Line number of the row last returned by next() (1-based; header is 1).
  std::size_t line() const { return line_no_; }
  const std::string& name() const { return name_; }

  /// "name:line:col: message" for the current row.
  [[nodiscard]] CsvError error_at(std::size_t column, std::string_view message) const;

  /// Parses field `index` of the current row as a double (accepts "nan",
  /// "inf"; rejects empty and trailing garbage); throws CsvError naming the
  /// column otherwise.
  double number(const std::vector<CsvField>& fields, std::size_t index) const;

 private:
  std::istream& in_;
  std::string name_;
  std::vector<std::string> header_;
  std::string line_;
  std::size_t line_no_ = 0;
};

/// Splits one line at commas (no quoting). Columns are 1-based.
std::vector<CsvField> split_csv_line(std::string_view line);

}  // namespace demtrack::daemon
