#include "devices/dbc/dbc_database.hpp"

namespace demtrack::dbc {

const Signal* Message::find_signal(std::string_view n) const {
  const int i = signal_index(n);
  return i < 0 ? nullptr : &signals[static_cast<std::size_t>(i)];
}

int Message::signal_index(std::string_view n) const {
  for (std::size_t i = 0; i < signals.size(); ++i) {
    if (signals[i].name == n) return static_cast<int>(i);
  }
  return -1;
}

const Message* Database::find(std::uint32_t can_id) const {
  const std::uint32_t key = can_id & 0x9FFFFFFFU;  // drop RTR and ERR flags
  for (const auto& m : messages) {
    if (m.can_id() == key) return &m;
  }
  return nullptr;
}

const Message* Database::find(std::string_view n) const {
  for (const auto& m : messages) {
    if (m.name == n) return &m;
  }
  return nullptr;
}

const AttributeDefinition* Database::find_attribute(std::string_view n) const {
  for (const auto& a : attribute_definitions) {
    if (a.name == n) return &a;
  }
  return nullptr;
}

}  // namespace demtrack::dbc
