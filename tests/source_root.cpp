#include "tests/source_root.hpp"

namespace demtrack::test {

const std::string& source_root() {
  static const std::string root = DEMTRACK_SOURCE_ROOT;
  return root;
}

std::string shared_dir() { return source_root() + "/../shared"; }

}  // namespace demtrack::test
