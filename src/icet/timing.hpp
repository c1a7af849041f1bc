// The timers behind IceT's timing state values (ICET_RENDER_TIME, ICET_BUFFER_READ_TIME, ...).
#pragma once

#include "icet/state.hpp"

namespace sortlast::icet {

// Sets every timing value and ICET_BYTES_SENT of `s` to 0 (the start of each frame).
void reset_timing(State& s);

// Seconds since an arbitrary start, as icetWallTime.
double wall_time();

// Adds `seconds` to the double `pname` of `s`.
void add_time(State& s, IceTEnum pname, double seconds);

}  // namespace sortlast::icet
