// DBC text -> dbc::Database. Statements understood: VERSION, NS_, BS_,
// BU_, VAL_TABLE_, BO_, SG_ (with M / m<N> / m<N>M), BO_TX_BU_, CM_,
// BA_DEF_, BA_DEF_DEF_, BA_, VAL_, SIG_VALTYPE_, SG_MUL_VAL_; other known
// DBC sections (EV_, SIG_GROUP_, BA_DEF_REL_, ...) are skipped to their
// ';'. Anything else is an error with its line and column.
//
// Tolerated, as cantools and the Vector tools accept them (each a counted
// ParseWarning, the database is still returned): a BU_ node list continued
// on the following lines; CM_, VAL_, BA_, SIG_VALTYPE_ and SG_MUL_VAL_
// naming a message or signal that does not exist (the statement is
// dropped); a VAL_ / VAL_TABLE_ at the very end of the file without its
// ';'; signals of one message that share bits while both can be present
// (cantools refuses these only in its strict mode; decoding each signal
// from its own bits stays well defined). The VECTOR__INDEPENDENT_SIG_MSG
// placeholder is recognised by its name, whatever its id.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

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

enum class WarningKind : std::uint8_t {
  unknown_reference,    ///< CM_/VAL_/BA_/... names a message or signal not defined; dropped
  missing_semicolon,    ///< the file ends inside a value list (its ';' missing)
  overlapping_signals,  ///< two signals of one message share bits and can both be present
};
std::string_view to_string(WarningKind k);

struct ParseWarning {
  WarningKind kind = WarningKind::unknown_reference;
  int line = 0;    ///< 1-based
  int column = 0;  ///< 1-based
  std::string message;

  /// "line:column: warning: message".
  std::string to_string() const;
};

struct ParseResult {
  std::optional<Database> database;
  std::optional<ParseError> error;     ///< set exactly when database is not
  std::vector<ParseWarning> warnings;  ///< input tolerated (see above): statements, then overlaps
  std::size_t warning_count(WarningKind k) const;
};

/// Parses DBC text. Besides syntax, checks that every signal fits its
/// message, float signals are 32/64 bits, ids and names are unique, and
/// multiplexed signals have a multiplexer; references (CM_, BA_, VAL_,
/// SIG_VALTYPE_, SG_MUL_VAL_) to messages and signals that do not exist are
/// warnings.
ParseResult parse(std::string_view text);

/// Reads and parses a file; errors carry the path.
ParseResult parse_file(const std::string& path);

}  // namespace demtrack::dbc
