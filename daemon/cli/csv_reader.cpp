#include "daemon/cli/csv_reader.hpp"

#include <charconv>
#include <system_error>

namespace demtrack::daemon {

namespace {

bool getline_stripped(std::istream& in, std::string& line) {
  if (!std::getline(in, line)) return false;
  if (!line.empty() && line.back() == '\r') line.pop_back();  // CRLF files
  return true;
}

bool blank(std::string_view s) { return s.find_first_not_of(" \t") == std::string_view::npos; }

std::string_view trim(std::string_view s) {
  const auto b = s.find_first_not_of(" \t");
  if (b == std::string_view::npos) return {};
  const auto e = s.find_last_not_of(" \t");
  return s.substr(b, e - b + 1);
}

}  // namespace

std::vector<CsvField> split_csv_line(std::string_view line) {
  std::vector<CsvField> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    const std::size_t end = comma == std::string_view::npos ? line.size() : comma;
    out.push_back(CsvField{line.substr(start, end - start), start + 1});
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

CsvReader::CsvReader(std::istream& in, std::string name) : in_(in), name_(std::move(name)) {
  while (getline_stripped(in_, line_)) {
    ++line_no_;
    if (blank(line_)) continue;
    for (const CsvField& f : split_csv_line(line_)) header_.emplace_back(trim(f.text));
    return;
  }
  throw CsvError(name_ + ": empty file (expected a header line)");
}

std::optional<std::size_t> CsvReader::find(std::string_view column) const {
  for (std::size_t i = 0; i < header_.size(); ++i) {
    if (header_[i] == column) return i;
  }
  return std::nullopt;
}

bool CsvReader::next(std::vector<CsvField>& fields) {
  while (getline_stripped(in_, line_)) {
    ++line_no_;
    if (blank(line_)) continue;
    fields = split_csv_line(line_);
    if (fields.size() != header_.size()) {
      throw error_at(1, "expected " + std::to_string(header_.size()) + " fields, got " +
                            std::to_string(fields.size()));
    }
    return true;
  }
  if (in_.bad()) throw CsvError(name_ + ": read error after line " + std::to_string(line_no_));
  return false;
}

CsvError CsvReader::error_at(std::size_t column, std::string_view message) const {
  return CsvError(name_ + ":" + std::to_string(line_no_) + ":" + std::to_string(column) + ": " +
                  std::string(message));
}

double CsvReader::number(const std::vector<CsvField>& fields, std::size_t index) const {
  const CsvField& f = fields.at(index);
  const std::string_view text = trim(f.text);
  const std::string where = "column '" + header_.at(index) + "': ";
  if (text.empty()) throw error_at(f.column, where + "empty field");
  double v = 0.0;
  const char* first = text.data();
  const char* last = text.data() + text.size();
  if (*first == '+') ++first;  // from_chars does not take a leading '+'
  const auto [ptr, ec] = std::from_chars(first, last, v);
  if (ec == std::errc::result_out_of_range) {
    throw error_at(f.column, where + "'" + std::string(text) + "' is out of range");
  }
  if (ec != std::errc() || ptr != last) {
    throw error_at(f.column, where + "'" + std::string(text) + "' is not a number");
  }
  return v;
}

}  // namespace demtrack::daemon
