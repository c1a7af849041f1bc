#include "sortlast/io/frame_writer.hpp"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace sortlast
