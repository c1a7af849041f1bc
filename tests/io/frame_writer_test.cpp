#include "sortlast/io/frame_writer.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace sortlast {
namespace {

TEST(FrameWriter, RunsTheJobsInTheOrderGiven) {
  std::vector<int> done;
  std::mutex mutex;
  FrameWriter writer(2);
  for (int i = 0; i < 20; ++i)
    writer.submit([&, i] {
      std::this_thread::sleep_for(std::chrono::microseconds(100 * (i % 3)));
      std::lock_guard lock(mutex);
      done.push_back(i);
    });
  EXPECT_EQ(writer.finish(), "");
  std::vector<int> expected;
  for (int i = 0; i < 20; ++i) expected.push_back(i);
  EXPECT_EQ(done, expected);
}

TEST(FrameWriter, TheFirstFailureIsKeptAndTheJobsAfterItAreDropped) {
  std::atomic<int> ran{0};
  FrameWriter writer(1);
  writer.submit([&] { ++ran; });
  writer.submit([] { throw std::runtime_error("frame_0001.png: disk full"); });
  writer.submit([] { throw std::runtime_error("a later failure"); });
  for (int i = 0; i < 5; ++i) writer.submit([&] { ++ran; });
  EXPECT_EQ(writer.finish(), "frame_0001.png: disk full");
  EXPECT_EQ(writer.error(), "frame_0001.png: disk full");
  EXPECT_EQ(ran.load(), 1);
}

TEST(FrameWriter, TheDestructorRunsWhatIsStillQueued) {
  std::atomic<int> ran{0};
  {
    FrameWriter writer(3);
    for (int i = 0; i < 3; ++i)
      writer.submit([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
        ++ran;
      });
  }
  EXPECT_EQ(ran.load(), 3);
}

TEST(FrameWriter, RejectsAQueueOfNoJobs) { EXPECT_THROW(FrameWriter(0), std::invalid_argument); }

int this_thread_nice() { return ::getpriority(PRIO_PROCESS, static_cast<id_t>(::syscall(SYS_gettid))); }

TEST(FrameWriter, TheJobsRunAtTheNiceValueAskedFor) {
  const int mine = this_thread_nice();
  for (const int niceness : {0, 7}) {
    int seen = -100;
    FrameWriter writer(2, niceness);
    writer.submit([&] { seen = this_thread_nice(); });
    EXPECT_EQ(writer.finish(), "");
    const int expected = std::min(19, mine + niceness) - mine;  // lowering one's priority is always allowed
    EXPECT_EQ(writer.niceness(), expected);
    EXPECT_EQ(seen, mine + expected);
  }
  EXPECT_EQ(this_thread_nice(), mine);  // the caller's own is left alone
  EXPECT_THROW(FrameWriter(2, -1), std::invalid_argument);
  EXPECT_THROW(FrameWriter(2, 20), std::invalid_argument);
}

TEST(FrameWriter, ALowPriorityWriterStillRunsEveryJobInOrder) {
  std::vector<int> done;
  FrameWriter writer(1, 19);
  for (int i = 0; i < 10; ++i) writer.submit([&done, i] { done.push_back(i); });  // one job at a time
  EXPECT_EQ(writer.finish(), "");
  EXPECT_EQ(done, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9}));
}

}  // namespace
}  // namespace sortlast
