// parallel_for and parallel_chunks: every iteration exactly once, whatever the size and thread count;
// an exception reaches the caller; one thread means the calling thread.
#include <crownlink/core/parallel.h>

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <thread>
#include <vector>

using namespace crownlink;

TEST(Parallel, EveryIterationRunsExactlyOnce) {
  for (int n : {0, 1, 255, 1024, 5000, 100000}) {
    for (int threads : {0, 1, 2, 3}) {
      std::vector<std::atomic<int>> seen(static_cast<size_t>(n));
      ChunkOptions o;
      o.max_threads = threads;
      o.chunk = 100;
      o.min_per_thread = 10;
      parallel_chunks(
          n,
          [&](int b, int e) {
            ASSERT_LE(0, b);
            ASSERT_LT(b, e);
            ASSERT_LE(e, n);
            for (int i = b; i < e; ++i) seen[static_cast<size_t>(i)]++;
          },
          o);
      for (int i = 0; i < n; ++i) ASSERT_EQ(seen[static_cast<size_t>(i)].load(), 1) << n << " " << threads << " " << i;
    }
    std::vector<std::atomic<int>> seen(static_cast<size_t>(n));
    parallel_for(
        n, [&](int i) { seen[static_cast<size_t>(i)]++; }, 100);
    for (int i = 0; i < n; ++i) ASSERT_EQ(seen[static_cast<size_t>(i)].load(), 1);
  }
}

TEST(Parallel, AnExceptionReachesTheCaller) {
  ChunkOptions o;
  o.chunk = 10;
  o.min_per_thread = 10;
  EXPECT_THROW(parallel_chunks(
                   10000,
                   [](int b, int) {
                     if (b >= 5000) throw std::runtime_error("x");
                   },
                   o),
               std::runtime_error);
  EXPECT_THROW(parallel_for(
                   10000,
                   [](int i) {
                     if (i == 7777) throw std::runtime_error("x");
                   },
                   10),
               std::runtime_error);
}

TEST(Parallel, OneThreadIsTheCallingThread) {
  ChunkOptions o;
  o.max_threads = 1;
  const std::thread::id me = std::this_thread::get_id();
  int calls = 0;
  parallel_chunks(
      50000,
      [&](int b, int e) {
        EXPECT_EQ(std::this_thread::get_id(), me);
        EXPECT_EQ(b, 0);
        EXPECT_EQ(e, 50000);
        ++calls;
      },
      o);
  EXPECT_EQ(calls, 1);
}
