// Deliberate violation: an output knows no station.
#include "daemon/outputs/missing.hpp"
#include "daemon/station/station.hpp"
