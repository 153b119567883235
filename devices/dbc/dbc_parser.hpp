// DBC text -> dbc::Database. Statements understood: VERSION, NS_, BS_,
// BU_, VAL_TABLE_, BO_, SG_ (with M / m<N> / m<N>M), BO_TX_BU_, CM_,
// BA_DEF_, BA_DEF_DEF_, BA_, VAL_, SIG_VALTYPE_, SG_MUL_VAL_; other known
// DBC sections (EV_, SIG_GROUP_, BA_DEF_REL_, ...) are skipped to their
// ';'. Anything else is an error with its line and column.
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "devices/dbc/dbc_database.hpp"

namespace demtrack::dbc {

struct ParseError {
  std::string file;  ///< empty for text parsed from memory
  int line = 0;      ///< 1-based
  int column = 0;    ///< 1-based
  std::string message;

  /// "file:line:column: message" (file omitted when empty).
  std::string to_string() const;
};

struct ParseResult {
  std::optional<Database> database;
  std::optional<ParseError> error;  ///< set exactly when database is not
};

/// Parses DBC text. Besides syntax, checks that every signal fits its
/// message, float signals are 32/64 bits, references (CM_, BA_, VAL_,
/// SIG_VALTYPE_, SG_MUL_VAL_) name existing messages and signals, ids and
/// names are unique, and multiplexed signals have a multiplexer.
ParseResult parse(std::string_view text);

/// Reads and parses a file; errors carry the path.
ParseResult parse_file(const std::string& path);

}  // namespace demtrack::dbc
