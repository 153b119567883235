// ROS 2 name tokens: what a station's name must be to sit inside a ROS 2
// topic name (rt/<station>/joint_states) and a tf frame id unchanged.
#pragma once

#include <string_view>

namespace demtrack::daemon {

/// The rule, for error messages.
inline constexpr std::string_view kRos2NameTokenRule =
    "a letter first, then letters, digits and '_' only, never two '_' in a row";

/// True when `s` is a ROS 2 name token: [A-Za-z][A-Za-z0-9_]* without
/// "__" (ROS 2 reserves repeated underscores).
constexpr bool is_ros2_name_token(std::string_view s) {
  if (s.empty()) return false;
  const auto letter = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z'); };
  if (!letter(s.front())) return false;
  char previous = 0;
  for (const char c : s) {
    if (!letter(c) && !(c >= '0' && c <= '9') && c != '_') return false;
    if (c == '_' && previous == '_') return false;
    previous = c;
  }
  return true;
}

}  // namespace demtrack::daemon
