// vmfer/sdk/nn/workers.hpp -- the compute threads of one learner: independent
// tasks (one per critic of an ensemble) run side by side, and the results
// are the same bits whatever the number of threads.
//
// A run's `run.threads` reaches an algorithm as its setup's num_threads. The
// SDK's algorithms spend them on the K critics of their ensemble: critic k's
// forward and backward passes, its Adam step and its Polyak update are
// independent of critic j's, so with T threads the K critics are spread over
// them, each thread computing whole critics with single-threaded BLAS. Every
// floating-point operation is then the same, in the same order, as with one
// thread: the per-critic results are combined afterwards, in critic order, by
// the calling thread. (Letting BLAS split each product over threads instead
// gives other bits and, at these sizes, little speed.)
//
// run(count, task) calls task(0) ... task(count - 1), task i on thread
// i mod T (thread 0 is the caller), and returns when all are done. A task
// must only touch what belongs to its index. The worker threads flush
// denormals like the caller (denormals.hpp), so that both compute alike.
// One Workers serves one learner; run() is not re-entrant.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

#include "denormals.hpp"

namespace vmfer::sdk::nn {

class Workers {
 public:
  /// threads >= 1: the caller and threads - 1 worker threads.
  explicit Workers(int threads = 1) {
    for (int t = 1; t < threads; ++t)
      threads_.emplace_back([this, t] { loop(t); });
  }
  Workers(const Workers &) = delete;
  Workers &operator=(const Workers &) = delete;
  ~Workers() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto &t : threads_) t.join();
  }

  int threads() const { return int(threads_.size()) + 1; }

  /// Runs task(i) for i = 0 .. count - 1, i on thread i mod threads(); the
  /// first exception a task throws is rethrown here once all have ended.
  template <class Task>
  void run(int count, Task &&task) {
    if (threads_.empty() || count <= 1) {
      for (int i = 0; i < count; ++i) task(i);
      return;
    }
    std::function<void(int)> f = [&task](int i) { task(i); };
    {
      std::lock_guard<std::mutex> lock(mutex_);
      task_ = &f;
      count_ = count;
      pending_ = int(threads_.size());
      error_ = nullptr;
      ++generation_;
    }
    wake_.notify_all();
    share(0);
    std::unique_lock<std::mutex> lock(mutex_);
    done_.wait(lock, [this] { return pending_ == 0; });
    task_ = nullptr;
    if (error_) std::rethrow_exception(error_);
  }

 private:
  // Thread t's share of the current run: t, t + T, t + 2T, ...
  void share(int t) {
    const int T = threads();
    for (int i = t; i < count_; i += T) {
      try {
        (*task_)(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(mutex_);
        if (!error_) error_ = std::current_exception();
      }
    }
  }

  void loop(int t) {
    const FlushDenormals no_denormals;  // as the caller's computations
    uint64_t seen = 0;
    for (;;) {
      {
        std::unique_lock<std::mutex> lock(mutex_);
        wake_.wait(lock, [&] { return stop_ || generation_ != seen; });
        if (stop_) return;
        seen = generation_;
      }
      share(t);
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (--pending_ == 0) done_.notify_one();
      }
    }
  }

  std::vector<std::thread> threads_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  const std::function<void(int)> *task_ = nullptr;
  int count_ = 0, pending_ = 0;
  uint64_t generation_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
};

}  // namespace vmfer::sdk::nn
