// vmfer/sdk/nn/workers.hpp -- the compute threads of one learner: independent
// tasks run side by side, and the results are the same bits whatever the
// number of threads.
//
// A run's `run.threads` reaches an algorithm as its setup's num_threads. The
// SDK's algorithms spend them in two ways, each with single-threaded BLAS on
// every thread:
//
//  - the K critics of their ensemble: critic k's forward and backward
//    passes, its Adam step and its Polyak update are independent of critic
//    j's, so the K critics are spread over the threads, each thread
//    computing whole critics; the per-critic results are combined
//    afterwards, in critic order, by the calling thread;
//  - the passes of one network that no other thread could run beside it
//    (the actor's, TD3's critic 1 in the actor step): split_parts() and
//    split_range() cut such a pass into contiguous ranges of independent
//    items (the columns of a layer's product, the entries of an Adam
//    step), one range per thread (mlp.hpp, adam.hpp; split() for
//    element-wise passes).
//
// Either way every floating-point operation is the same, in the same order,
// as with one thread. (Letting BLAS split each product over threads instead
// gives other bits and, at these sizes, little speed.)
//
// run(count, task) calls task(0) ... task(count - 1), task i on thread
// i mod T (thread 0 is the caller), and returns when all are done. A task
// must only touch what belongs to its index. The worker threads flush
// denormals like the caller (denormals.hpp), so that both compute alike.
// One Workers serves one learner. run() is not re-entrant: a task must not
// call run() of the same Workers (nor split() with it), and run() throws
// std::logic_error when one does, instead of deadlocking.
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <stdexcept>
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
  /// The number of run() calls so far that used the worker threads (for
  /// tests and profiles; read it on the thread that calls run()).
  uint64_t runs() const { return generation_; }

  /// Runs task(i) for i = 0 .. count - 1, i on thread i mod threads(); the
  /// first exception a task throws is rethrown here once all have ended.
  template <class Task>
  void run(int count, Task &&task) {
    if (threads_.empty() || count <= 1) {
      for (int i = 0; i < count; ++i) task(i);
      return;
    }
    if (busy_.exchange(true))
      throw std::logic_error("Workers::run called from inside a task");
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
    busy_ = false;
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
  std::atomic<bool> busy_{false};  // a run() is under way
};

/// A range [begin, end) of items.
struct Range {
  std::size_t begin = 0, end = 0;
};

/// The number of ranges a pass over count items is cut into: one per thread
/// of workers, but fewer when a range would hold fewer than min_items (below
/// that, waking a thread costs more than it saves). 1 (do not split) without
/// workers or with one thread.
inline int split_parts(const Workers *workers, std::size_t count,
                       std::size_t min_items) {
  if (workers == nullptr || workers->threads() == 1) return 1;
  const std::size_t most = min_items > 0 ? count / min_items : count;
  return int(std::clamp<std::size_t>(most, 1, workers->threads()));
}

/// Range p of the parts ranges that cut [0, count) into nearly equal
/// contiguous pieces, in order, with the inner boundaries rounded to the
/// nearest multiple of align. Every range is non-empty when count / parts
/// > align.
inline Range split_range(std::size_t count, int parts, int p,
                         std::size_t align) {
  const auto boundary = [&](int q) -> std::size_t {
    if (q >= parts) return count;
    const std::size_t exact = count * std::size_t(q) / std::size_t(parts);
    return (exact + align / 2) / align * align;
  };
  return {boundary(p), boundary(p + 1)};
}

/// body(begin, end) over ranges that cut [0, count) into
/// split_parts(workers, count, min_items) pieces (boundaries at multiples of
/// 16 items: neighbouring ranges of a float array share no cache line), one
/// task per range on the workers; with one piece, body(0, count) on the
/// calling thread, so a pass without workers runs exactly as a plain loop
/// would. The body must only write what belongs to its range; for
/// element-wise passes. min_items >= 32.
template <class Body>
void split(Workers *workers, std::size_t count, std::size_t min_items,
           Body &&body) {
  const int parts = split_parts(workers, count, min_items);
  if (parts == 1) {
    body(std::size_t(0), count);
    return;
  }
  workers->run(parts, [&](int p) {
    const Range r = split_range(count, parts, p, 16);
    body(r.begin, r.end);
  });
}

}  // namespace vmfer::sdk::nn
