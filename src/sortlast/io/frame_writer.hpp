// Writing a run's frames on a thread of its own, one after another in the order given, so that
// compressing, writing and syncing one frame's files overlaps rendering and compositing the next.
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <functional>
#include <mutex>
#include <string>
#include <thread>

namespace sortlast {

class FrameWriter {
 public:
  // Starts the thread. At most `queue_depth` (>= 1) jobs wait at a time; submit() blocks beyond.
  // The thread's nice value is raised by `niceness` (0..19; Linux sets it per thread), so that a
  // job woken by submit() yields the core to the caller instead of preempting it: on a machine
  // whose every core renders, the job then runs in the caller's render, not after it.
  explicit FrameWriter(std::size_t queue_depth = 2, int niceness = 0);
  FrameWriter(const FrameWriter&) = delete;
  FrameWriter& operator=(const FrameWriter&) = delete;
  // Runs the jobs still queued, then stops the thread.
  ~FrameWriter();

  // Queues `job`, which owns whatever it writes (the thread runs it later). A job that throws
  // records its message; the jobs after it are dropped.
  void submit(std::function<void()> job);
  // The message of the first job that failed, or "". Safe to call at any time.
  std::string error() const;
  // Waits until every queued job has run; returns error().
  std::string finish();
  // The thread's nice value over the caller's as set (0 when the system refused to lower it).
  int niceness() const;

 private:
  void work();

  const std::size_t queue_depth_;
  mutable std::mutex mutex_;
  std::condition_variable changed_;
  std::deque<std::function<void()>> jobs_;
  bool busy_ = false, stopping_ = false;
  int niceness_ = 0;
  std::string error_;
  std::thread thread_;
};

}  // namespace sortlast
