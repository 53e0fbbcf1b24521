// The worker threads parallel_for and parallel_chunks run on. See parallel.h.
#include <crownlink/core/parallel.h>

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <pthread.h>

namespace crownlink::detail {
namespace {

thread_local bool tls_is_worker = false;

/// Worker k (from 1) runs part k of each job that wants it, then waits for the next job. One job at a
/// time: `busy` is taken by the thread that hands a job out, until every part has returned.
class Workers {
 public:
  bool run(int threads, void (*job)(void*, int), void* context) {
    if (tls_is_worker) return false;  // a loop inside a part: the workers are all taken by its job
    bool expected = false;
    if (!busy_.compare_exchange_strong(expected, true, std::memory_order_acquire)) return false;
    const int wanted = threads - 1;
    {
      std::unique_lock<std::mutex> lock(mutex_);
      try {
        while (static_cast<int>(started_) < wanted) {
          // Lives as long as the process; it takes jobs handed out after `generation_`, this one included.
          std::thread(&Workers::loop, this, static_cast<int>(started_) + 1, generation_).detach();
          ++started_;
        }
      } catch (const std::system_error&) {
        busy_.store(false, std::memory_order_release);
        return false;
      }
      job_ = job;
      context_ = context;
      wanted_ = wanted;
      remaining_ = wanted;
      ++generation_;
    }
    work_.notify_all();
    std::exception_ptr error;
    try {
      job(context, 0);
    } catch (...) {  // not expected (parallel_for's parts catch), but the other parts use `context` still
      error = std::current_exception();
    }
    {
      std::unique_lock<std::mutex> lock(mutex_);
      done_.wait(lock, [&] { return remaining_ == 0; });
    }
    busy_.store(false, std::memory_order_release);
    if (error) std::rethrow_exception(error);
    return true;
  }

 private:
  void loop(int k, std::uint64_t seen) {
    tls_is_worker = true;
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      work_.wait(lock, [&] { return generation_ != seen; });
      seen = generation_;
      if (k > wanted_) continue;  // not needed for this job
      void (*job)(void*, int) = job_;
      void* context = context_;
      lock.unlock();
      job(context, k);
      lock.lock();
      if (--remaining_ == 0) done_.notify_one();
    }
  }

  std::atomic<bool> busy_{false};
  std::mutex mutex_;
  std::condition_variable work_, done_;
  unsigned started_ = 0;  // workers 1..started_ exist
  std::uint64_t generation_ = 0;
  void (*job_)(void*, int) = nullptr;
  void* context_ = nullptr;
  int wanted_ = 0, remaining_ = 0;
};

Workers*& workers_instance();

// A child of fork() has none of the parent's threads: it starts workers of its own.
void start_afresh_after_fork() {
  workers_instance() = new Workers;
}

/// Never destroyed: detached workers may still wait on it while the process exits.
Workers*& workers_instance() {
  static Workers* instance = [] {
    pthread_atfork(nullptr, nullptr, start_afresh_after_fork);
    return new Workers;
  }();
  return instance;
}

}  // namespace

bool run_on_workers(int threads, void (*job)(void*, int), void* context) {
  return workers_instance()->run(threads, job, context);
}

}  // namespace crownlink::detail
