// The tests of lib/src/base/parallel.h, the library's one fan-out.
#include "base/parallel.h"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <string>
#include <vector>

namespace eocal {
namespace internal {
namespace {

TEST(Parallel, EveryIndexOnceWhateverTheThreads) {
  for (int threads : {0, 1, 2, 7}) {
    for (int n : {0, 1, 5, 1000}) {
      std::vector<std::atomic<int>> seen(n);
      ParallelForEachIndex(n, threads, [&](int i) { ++seen[i]; });
      for (int i = 0; i < n; ++i) EXPECT_EQ(seen[i].load(), 1) << n << " " << threads;
      std::vector<int> covered(n, 0);
      ParallelForChunks(n, threads, [&](int, int begin, int end) {
        for (int i = begin; i < end; ++i) ++covered[i];
      });
      for (int i = 0; i < n; ++i) EXPECT_EQ(covered[i], 1);
    }
  }
}

TEST(Parallel, TheLowestWorkersExceptionAfterAllHaveRun) {
  std::atomic<int> ran{0};
  try {
    RunOnThreads(4, [&](int k) {
      ++ran;
      if (k >= 1) throw std::runtime_error("worker " + std::to_string(k));
    });
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "worker 1");
  }
  EXPECT_EQ(ran.load(), 4);
}

}  // namespace
}  // namespace internal
}  // namespace eocal
