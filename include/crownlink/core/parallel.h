#pragma once
/// @file parallel.h
/// parallel_for: independent loop iterations on the machine's cores (std::thread, no pool kept).
#include <algorithm>
#include <exception>
#include <thread>
#include <vector>

namespace crownlink {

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
  std::vector<std::thread> pool;
  std::vector<std::exception_ptr> errors(threads);
  auto run = [&](int t) {
    try {
      const long begin = static_cast<long>(n) * t / threads, end = static_cast<long>(n) * (t + 1) / threads;
      for (long i = begin; i < end; ++i) body(static_cast<int>(i));
    } catch (...) {
      errors[t] = std::current_exception();
    }
  };
  for (int t = 1; t < threads; ++t) pool.emplace_back(run, t);
  run(0);  // the calling thread takes the first block
  for (std::thread& th : pool) th.join();
  for (const std::exception_ptr& e : errors)
    if (e) std::rethrow_exception(e);
}

}  // namespace crownlink
