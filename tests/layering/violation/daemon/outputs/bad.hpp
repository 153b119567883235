// Deliberate violation: an output knows no station.
// clang-format off
#include "daemon/station/station.hpp"
#include "daemon/outputs/missing.hpp"
// clang-format on
