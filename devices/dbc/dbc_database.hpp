// In-memory model of a DBC file (CAN database): messages, signals, value
// tables, comments, attributes and multiplexing. Built by dbc_parser.hpp,
// used by dbc_codec.hpp. PROTOCOLS.md §5.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace demtrack::dbc {

/// Bit order of a signal. DBC numbers bits LSB0 in both orders: bit b is
/// byte b/8, bit b%8 (0 = least significant).
enum class ByteOrder : std::uint8_t {
  little_endian,  ///< `@1`, Intel: start bit is the LSB, the signal runs upward
  big_endian,     ///< `@0`, Motorola: start bit is the MSB, "sawtooth" order
};

/// How the raw bits are interpreted (SIG_VALTYPE_).
enum class ValueType : std::uint8_t {
  integer,  ///< signed or unsigned integer of `length` bits
  float32,  ///< IEEE-754 binary32 (SIG_VALTYPE_ 1), length 32
  float64,  ///< IEEE-754 binary64 (SIG_VALTYPE_ 2), length 64
};

/// A signal's part in multiplexing.
enum class MuxRole : std::uint8_t {
  none,         ///< always present
  multiplexer,  ///< `M`: its value selects other signals
  multiplexed,  ///< `m<N>`: present when its multiplexer has a value in `mux_ranges`
  both,         ///< `m<N>M`: multiplexed itself and a multiplexer (extended multiplexing)
};

/// An inclusive range of multiplexer values.
struct MuxRange {
  std::uint64_t low = 0;
  std::uint64_t high = 0;
};

/// An attribute value: INT/HEX/ENUM index as integer, FLOAT as double,
/// STRING (and ENUM given by name) as string.
using AttributeValue = std::variant<std::int64_t, double, std::string>;

struct Signal {
  std::string name;
  unsigned start_bit = 0;  ///< as written in the DBC (LSB0 numbering)
  unsigned length = 1;     ///< bits, 1..64
  ByteOrder order = ByteOrder::little_endian;
  bool is_signed = false;
  ValueType value_type = ValueType::integer;
  double factor = 1.0;  ///< physical = raw * factor + offset
  double offset = 0.0;
  double minimum = 0.0;  ///< declared physical range (informative; [0|0] = unspecified)
  double maximum = 0.0;
  std::string unit;
  std::vector<std::string> receivers;
  MuxRole mux_role = MuxRole::none;
  /// Index (in Message::signals) of the signal whose value selects this
  /// one; -1 when not multiplexed.
  int multiplexer = -1;
  std::vector<MuxRange> mux_ranges;
  std::map<std::int64_t, std::string> value_descriptions;  ///< VAL_
  std::string comment;                                     ///< CM_ SG_
  std::map<std::string, AttributeValue> attributes;        ///< BA_ ... SG_
  int line = 0;                                            ///< where SG_ was written
};

struct Message {
  std::uint32_t id = 0;   ///< frame id without the extended flag
  bool extended = false;  ///< 29-bit id (bit 31 set in the DBC's BO_ id)
  std::string name;
  unsigned size = 0;  ///< data length in bytes (the DBC "DLC")
  std::string sender;
  std::vector<Signal> signals;
  std::string comment;
  std::map<std::string, AttributeValue> attributes;
  int line = 0;

  /// The Linux can_id of this message (id | kCanEffFlag when extended).
  std::uint32_t can_id() const { return extended ? (id | 0x80000000U) : id; }
  const Signal* find_signal(std::string_view name) const;
  int signal_index(std::string_view name) const;
};

enum class AttributeObject : std::uint8_t { network, node, message, signal, env_var };
enum class AttributeKind : std::uint8_t { integer, hex, floating, string, enumeration };

struct AttributeDefinition {
  std::string name;
  AttributeObject object = AttributeObject::network;
  AttributeKind kind = AttributeKind::integer;
  double minimum = 0;
  double maximum = 0;
  std::vector<std::string> enum_values;
  std::optional<AttributeValue> default_value;  ///< BA_DEF_DEF_
};

struct Database {
  std::string version;
  std::vector<std::string> nodes;
  std::vector<Message> messages;
  std::map<std::string, std::map<std::int64_t, std::string>> value_tables;  ///< VAL_TABLE_
  std::map<std::string, std::string> node_comments;
  std::string comment;  ///< network comment (CM_ "text";)
  std::vector<AttributeDefinition> attribute_definitions;
  std::map<std::string, AttributeValue> attributes;  ///< network attributes

  /// Message by Linux can_id (extended flag respected, RTR/ERR bits ignored).
  const Message* find(std::uint32_t can_id) const;
  const Message* find(std::string_view name) const;
  const AttributeDefinition* find_attribute(std::string_view name) const;
};

}  // namespace demtrack::dbc
