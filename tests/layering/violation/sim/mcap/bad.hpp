// Deliberate violation: the MCAP library stands alone.
#include "sim/motion/motion.hpp"
