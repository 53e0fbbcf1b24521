#pragma once
/// @file parallel.h
/// parallel_for and parallel_chunks: independent loop iterations on the machine's cores. They run on a
/// few worker threads the process keeps (started at the first loop; starting a thread costs about 40 us
/// here, and an update runs about 90 loops); a loop that finds the workers busy (another thread's loop,
/// or a loop inside a loop) starts threads of its own, as before the workers existed.
#include <algorithm>
#include <atomic>
#include <exception>
#include <system_error>
#include <thread>
#include <vector>

namespace crownlink {
namespace detail {

/// Runs job(context, t) for t in [1, threads) on the kept worker threads and job(context, 0) on the calling
/// thread, and returns when all of them have returned; `job` must not throw. False, with nothing run,
/// when the workers cannot take it: busy with another loop (of another thread, or the one this loop is
/// inside), or not startable. Thread safe.
bool run_on_workers(int threads, void (*job)(void*, int), void* context);

/// run_on_workers() for a callable, else threads started for this loop (the first `threads` - 1 of them
/// that can be started; a thread that cannot be is left out, so `run` must share the work itself when
/// fewer run).
template <class Run>
void run_threads(int threads, Run& run) {
  auto job = [](void* context, int t) { (*static_cast<Run*>(context))(t); };
  if (run_on_workers(threads, job, &run)) return;
  std::vector<std::thread> pool;
  pool.reserve(static_cast<size_t>(threads - 1));
  try {
    for (int t = 1; t < threads; ++t) pool.emplace_back(run, t);
  } catch (const std::system_error&) {
    // No more threads available: the ones started and the calling thread share the work.
  }
  run(0);  // the calling thread takes the first part
  for (std::thread& th : pool) th.join();
}

}  // namespace detail

/// Runs body(i) for every i in [0, n), in contiguous blocks on up to 8 hardware threads, one per
/// `min_per_thread` iterations at least (small loops run on the calling thread). The iterations must be
/// independent; the result must not depend on the thread count. The first exception thrown by any
/// iteration is rethrown on the calling thread after all threads have joined.
template <class Body>
void parallel_for(int n, const Body& body, int min_per_thread = 2048) {
  const int hw = static_cast<int>(std::thread::hardware_concurrency());
  const int threads = std::clamp(std::min(hw, n / std::max(min_per_thread, 1)), 1, 8);
  if (threads == 1) {
    for (int i = 0; i < n; ++i) body(i);
    return;
  }
  std::vector<std::exception_ptr> errors(threads);
  // Blocks in turn from an atomic counter: each block once, whichever threads run (a thread that could
  // not be started leaves its block to the others).
  std::atomic<int> next{0};
  auto run = [&](int) {
    for (int t; (t = next.fetch_add(1, std::memory_order_relaxed)) < threads;) {
      try {
        const long begin = static_cast<long>(n) * t / threads, end = static_cast<long>(n) * (t + 1) / threads;
        for (long i = begin; i < end; ++i) body(static_cast<int>(i));
      } catch (...) {
        errors[t] = std::current_exception();
      }
    }
  };
  detail::run_threads(threads, run);
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

/// Options of parallel_chunks.
struct ChunkOptions {
  int max_threads = 0;        ///< 0 = the hardware threads (at most 8); 1 = the calling thread only
  int chunk = 256;            ///< iterations handed out at a time, >= 1
  int min_per_thread = 1024;  ///< fewer iterations than this per thread: fewer threads
};

/// Runs body(begin, end) over [0, n) in chunks handed out one at a time through an atomic counter, so
/// that iterations of uneven cost (queries that search more or less) keep every thread busy; the
/// calling thread works too. When no more threads can be started, those running share the work. The
/// iterations must be independent. The first exception thrown by a chunk is rethrown on the calling
/// thread after all threads have joined (the chunks not yet started are then skipped).
template <class Body>
void parallel_chunks(int n, const Body& body, const ChunkOptions& options = {}) {
  const int hw = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  int threads = options.max_threads > 0 ? options.max_threads : std::min(hw, 8);
  threads = std::clamp(std::min(threads, n / std::max(options.min_per_thread, 1)), 1, 64);
  if (threads == 1) {
    if (n > 0) body(0, n);
    return;
  }
  const int chunk = std::max(options.chunk, 1);
  std::atomic<int> next{0};
  std::vector<std::exception_ptr> errors(static_cast<size_t>(threads));
  auto work = [&](int t) {
    try {
      for (;;) {
        const int b = next.fetch_add(chunk, std::memory_order_relaxed);
        if (b >= n) break;
        body(b, std::min(n, b + chunk));
      }
    } catch (...) {
      errors[static_cast<size_t>(t)] = std::current_exception();
      next.store(n, std::memory_order_relaxed);  // the others stop after their chunk
    }
  };
  detail::run_threads(threads, work);
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace crownlink
