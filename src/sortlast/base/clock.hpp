// The one clock of the project: seconds on the steady clock, and a stopwatch over it.
#pragma once

#include <chrono>
#include <ctime>

namespace sortlast {

// Seconds since an arbitrary fixed start (the steady clock's epoch): only differences mean
// anything, and they never go backwards.
inline double seconds_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

// Seconds of CPU time this process has used, over all its threads: beside seconds_now(), how
// busy the threads were.
inline double process_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Wall-clock timing of one step, in seconds.
class Stopwatch {
 public:
  Stopwatch() : start_(seconds_now()) {}
  // Seconds since construction or the previous lap, and restarts.
  double lap() {
    const double now = seconds_now();
    const double s = now - start_;
    start_ = now;
    return s;
  }

 private:
  double start_;
};

}  // namespace sortlast
