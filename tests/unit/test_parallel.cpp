// parallel_for and parallel_chunks: every iteration exactly once, whatever the size and thread count;
// an exception reaches the caller; one thread means the calling thread.
#include <crownlink/core/parallel.h>

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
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

TEST(Parallel, LoopsInsideLoopsRunEveryIterationOnce) {
  // The kept workers run one loop at a time: a loop inside a part (on a worker or on the calling
  // thread) starts threads of its own, and must neither wait for the busy workers nor lose iterations.
  constexpr int kOuter = 64, kInner = 3000;
  std::vector<std::atomic<int>> seen(static_cast<size_t>(kOuter * kInner));
  ChunkOptions o;
  o.chunk = 1;
  o.min_per_thread = 1;
  o.max_threads = 3;
  parallel_chunks(
      kOuter,
      [&](int b, int e) {
        for (int i = b; i < e; ++i)
          parallel_for(
              kInner, [&](int j) { seen[static_cast<size_t>(i) * kInner + static_cast<size_t>(j)]++; }, 100);
      },
      o);
  for (size_t k = 0; k < seen.size(); ++k) ASSERT_EQ(seen[k].load(), 1) << k;
}

TEST(Parallel, LoopsFromSeveralThreadsAtOnceAndManyInARow) {
  // Several threads hand out loops at the same time (the GUI's thread and the design worker): one gets
  // the workers, the others threads of their own. Each thread runs loops of 1 to 5 threads in a row, so
  // that workers are started while others wait and some sit a loop out.
  std::vector<std::thread> callers;
  std::atomic<int> wrong{0};
  callers.reserve(4);
  for (int c = 0; c < 4; ++c)
    callers.emplace_back([&, c] {
      for (int loop = 0; loop < 300; ++loop) {
        const int n = 500 + 37 * ((loop + c) % 11);
        std::vector<int> seen(static_cast<size_t>(n), 0);  // each entry written by one iteration only
        ChunkOptions o;
        o.max_threads = 1 + (loop + c) % 5;
        o.chunk = 7;
        o.min_per_thread = 1;
        parallel_chunks(
            n,
            [&](int b, int e) {
              for (int i = b; i < e; ++i) seen[static_cast<size_t>(i)]++;
            },
            o);
        parallel_for(
            n, [&](int i) { seen[static_cast<size_t>(i)]++; }, 64);
        for (int s : seen)
          if (s != 2) wrong++;
      }
    });
  for (std::thread& t : callers) t.join();
  EXPECT_EQ(wrong.load(), 0);
}

TEST(Parallel, AForkedChildRunsLoopsOnWorkersOfItsOwn) {
  parallel_for(
      10000, [](int) {}, 100);  // the parent's workers exist
  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    std::vector<std::atomic<int>> seen(10000);
    parallel_for(
        10000, [&](int i) { seen[static_cast<size_t>(i)]++; }, 100);
    for (auto& s : seen)
      if (s.load() != 1) _exit(1);
    _exit(0);
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));  // not hung: ctest's timeout would end the test
  EXPECT_EQ(WEXITSTATUS(status), 0);
}
