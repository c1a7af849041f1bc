// icetWallTime and the icetTiming*Begin/End pairs: each pair adds its wall time to one timing value
// of the current context (ICET_RENDER_TIME for icetTimingRenderBegin/End, and so on).
#include <chrono>

#include "icet/context.hpp"
#include "icet/timing.hpp"

namespace sortlast::icet {

void reset_timing(State& s) {
  for (IceTEnum t : {ICET_RENDER_TIME, ICET_BUFFER_READ_TIME, ICET_BUFFER_WRITE_TIME, ICET_COMPRESS_TIME,
                     ICET_INTERLACE_TIME, ICET_BLEND_TIME, ICET_COMPOSITE_TIME, ICET_COLLECT_TIME,
                     ICET_TOTAL_DRAW_TIME})
    s.set_double(t, 0.0);
  s.set_integer(ICET_DRAW_TIME_ID, 0);
  s.set_integer(ICET_SUBFUNC_TIME_ID, 0);
  s.set_integer(ICET_BYTES_SENT, 0);
}

double wall_time() {
  using clock = std::chrono::steady_clock;
  static const clock::time_point start = clock::now();
  return std::chrono::duration<double>(clock::now() - start).count();
}

void add_time(State& s, IceTEnum pname, double seconds) { s.set_double(pname, s.real(pname) + seconds); }

namespace {

// The start of each timer that is running; one per timing value (they never nest with themselves).
double started[ICET_STATE_SIZE];

void begin(IceTEnum pname) { started[pname] = wall_time(); }
void end(IceTEnum pname, const char* function) {
  if (State* s = current_state(function)) add_time(*s, pname, wall_time() - started[pname]);
}

}  // namespace
}  // namespace sortlast::icet

using namespace sortlast::icet;

extern "C" {

IceTDouble icetWallTime(void) { return wall_time(); }

void icetTimingRenderBegin(void) { begin(ICET_RENDER_TIME); }
void icetTimingRenderEnd(void) { end(ICET_RENDER_TIME, "icetTimingRenderEnd"); }
void icetTimingBufferReadBegin(void) { begin(ICET_BUFFER_READ_TIME); }
void icetTimingBufferReadEnd(void) { end(ICET_BUFFER_READ_TIME, "icetTimingBufferReadEnd"); }
void icetTimingBufferWriteBegin(void) { begin(ICET_BUFFER_WRITE_TIME); }
void icetTimingBufferWriteEnd(void) { end(ICET_BUFFER_WRITE_TIME, "icetTimingBufferWriteEnd"); }
void icetTimingCompressBegin(void) { begin(ICET_COMPRESS_TIME); }
void icetTimingCompressEnd(void) { end(ICET_COMPRESS_TIME, "icetTimingCompressEnd"); }
void icetTimingInterlaceBegin(void) { begin(ICET_INTERLACE_TIME); }
void icetTimingInterlaceEnd(void) { end(ICET_INTERLACE_TIME, "icetTimingInterlaceEnd"); }
void icetTimingBlendBegin(void) { begin(ICET_BLEND_TIME); }
void icetTimingBlendEnd(void) { end(ICET_BLEND_TIME, "icetTimingBlendEnd"); }
void icetTimingCollectBegin(void) { begin(ICET_COLLECT_TIME); }
void icetTimingCollectEnd(void) { end(ICET_COLLECT_TIME, "icetTimingCollectEnd"); }
void icetTimingDrawFrameBegin(void) { begin(ICET_TOTAL_DRAW_TIME); }
void icetTimingDrawFrameEnd(void) { end(ICET_TOTAL_DRAW_TIME, "icetTimingDrawFrameEnd"); }

}  // extern "C"
