// This process's memory use, for the statistics.
#pragma once

#include <cstdint>

namespace sortlast {

// The peak resident set size of this process so far, in bytes (getrusage's ru_maxrss); 0 when
// the system does not say.
std::int64_t peak_resident_bytes();

}  // namespace sortlast
