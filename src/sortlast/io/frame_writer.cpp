#include "sortlast/io/frame_writer.hpp"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>

#include <algorithm>
#include <exception>
#include <stdexcept>
#include <utility>

namespace sortlast {

FrameWriter::FrameWriter(std::size_t queue_depth, int niceness) : queue_depth_(queue_depth) {
  if (queue_depth < 1) throw std::invalid_argument("FrameWriter: queue depth must be at least 1");
  if (niceness < 0 || niceness > 19) throw std::invalid_argument("FrameWriter: niceness must be in 0..19");
  std::unique_lock lock(mutex_);
  bool started = false;
  thread_ = std::thread([this, niceness, &started] {
    {
      // Linux applies setpriority to one thread when given its id.
      std::lock_guard start_lock(mutex_);
      const auto tid = static_cast<id_t>(::syscall(SYS_gettid));
      errno = 0;
      const int base = ::getpriority(PRIO_PROCESS, tid);
      if (niceness > 0 && errno == 0 && ::setpriority(PRIO_PROCESS, tid, std::min(19, base + niceness)) == 0)
        niceness_ = std::min(19, base + niceness) - base;
      started = true;
    }
    changed_.notify_all();
    work();
  });
  changed_.wait(lock, [&] { return started; });
}

int FrameWriter::niceness() const {
  std::lock_guard lock(mutex_);
  return niceness_;
}

FrameWriter::~FrameWriter() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  thread_.join();
}

void FrameWriter::submit(std::function<void()> job) {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return jobs_.size() < queue_depth_; });
  if (!error_.empty()) return;
  jobs_.push_back(std::move(job));
  lock.unlock();
  changed_.notify_all();
}

std::string FrameWriter::error() const {
  std::lock_guard lock(mutex_);
  return error_;
}

std::string FrameWriter::finish() {
  std::unique_lock lock(mutex_);
  changed_.wait(lock, [&] { return jobs_.empty() && !busy_; });
  return error_;
}

void FrameWriter::work() {
  std::unique_lock lock(mutex_);
  for (;;) {
    changed_.wait(lock, [&] { return !jobs_.empty() || stopping_; });
    if (jobs_.empty()) return;  // stopping, and nothing left to run
    std::function<void()> job = std::move(jobs_.front());
    jobs_.pop_front();
    busy_ = true;
    lock.unlock();
    changed_.notify_all();
    std::string failure;
    try {
      job();
    } catch (const std::exception& e) {
      failure = e.what();
    } catch (...) {
      failure = "unknown failure while writing a frame";
    }
    job = nullptr;  // whatever the job owned is freed outside the lock
    lock.lock();
    busy_ = false;
    if (!failure.empty() && error_.empty()) {
      error_ = failure;
      jobs_.clear();
    }
    changed_.notify_all();
  }
}

}  // namespace sortlast
