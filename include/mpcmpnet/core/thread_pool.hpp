#pragma once
// A small persistent thread pool. The workers are created once, in the constructor; each
// parallel_for(n, fn) hands out the indices 0..n−1 dynamically (an atomic counter) to the
// workers and the calling thread, and blocks until all have run. No thread is created per call.
//
// worker_index is in [0, size()): 0 is the calling thread, 1..size()−1 the pool's threads, so a
// caller can keep one scratch buffer per worker index. Results must not depend on which worker
// ran an index (derive per-index random streams from the index, never from the worker).
//
// parallel_for calls are serialised (one at a time per pool); calling parallel_for from inside
// fn on the same pool is not supported (it would deadlock) and throws instead. The first
// exception thrown by fn is rethrown in the caller after every claimed index has finished.
//
// Waiting spins briefly before it blocks: the planners call parallel_for every few hundred
// microseconds (CEM iterations of one steer, Tree batches), and on a VM each futex sleep and
// wake-up cost tens of microseconds (16 % of the quadrotor's MP-Path profile). Workers spin
// for about kSpinPauses pause instructions after a call, then sleep on the condition variable;
// the caller is woken only if it sleeps.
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

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace mpcmpnet {

class ThreadPool {
 public:
  // threads ≤ 0 means std::thread::hardware_concurrency() (at least 1). threads == 1 runs
  // everything on the calling thread.
  explicit ThreadPool(int threads = 0) {
    if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    size_ = threads;
    workers_.reserve(static_cast<std::size_t>(threads - 1));
    for (int w = 1; w < threads; ++w) workers_.emplace_back([this, w] { worker_loop(w); });
  }

  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  ~ThreadPool() {
    {
      std::lock_guard<std::mutex> lk(m_);
      stop_.store(true, std::memory_order_relaxed);
    }
    cv_work_.notify_all();
    for (auto& t : workers_) t.join();
  }

  // Number of workers including the calling thread.
  int size() const { return size_; }

  // Runs fn(i, worker_index) for every i in [0, n); returns when all are done.
  template <class F>
  void parallel_for(std::size_t n, F&& fn) {
    if (n == 0) return;
    if (in_pool_call())
      throw std::logic_error("ThreadPool::parallel_for: nested call on the same pool");
    std::lock_guard<std::mutex> call_lock(call_m_);
    if (size_ == 1 || n == 1) {
      CallGuard g(this);
      for (std::size_t i = 0; i < n; ++i) fn(i, 0);
      return;
    }
    std::function<void(std::size_t, int)> task = [&fn](std::size_t i, int w) { fn(i, w); };
    bool wake;
    {
      std::lock_guard<std::mutex> lk(m_);
      task_ = &task;
      n_ = n;
      next_.store(0, std::memory_order_relaxed);
      error_ = nullptr;
      busy_.store(static_cast<int>(workers_.size()), std::memory_order_relaxed);
      generation_.fetch_add(1, std::memory_order_release);
      wake = sleepers_ > 0;  // sleepers_ changes only under m_
    }
    if (wake) cv_work_.notify_all();
    {
      CallGuard g(this);
      run_indices(0);
    }
    for (int k = 0; k < kSpinPauses && busy_.load(std::memory_order_acquire) != 0; ++k) pause();
    std::unique_lock<std::mutex> lk(m_);
    if (busy_.load(std::memory_order_acquire) != 0) {
      caller_sleeps_ = true;
      cv_done_.wait(lk, [this] { return busy_.load(std::memory_order_acquire) == 0; });
      caller_sleeps_ = false;
    }
    task_ = nullptr;
    if (error_) {
      std::exception_ptr e = error_;
      error_ = nullptr;
      std::rethrow_exception(e);
    }
  }

 private:
  struct CallGuard {
    explicit CallGuard(const ThreadPool* p) : prev(current()) { current() = p; }
    ~CallGuard() { current() = prev; }
    const ThreadPool* prev;
  };
  static const ThreadPool*& current() {
    thread_local const ThreadPool* p = nullptr;
    return p;
  }
  bool in_pool_call() const { return current() == this; }

  void run_indices(int w) {
    for (;;) {
      const std::size_t i = next_.fetch_add(1, std::memory_order_relaxed);
      if (i >= n_) return;
      try {
        (*task_)(i, w);
      } catch (...) {
        std::lock_guard<std::mutex> lk(m_);
        if (!error_) error_ = std::current_exception();
        next_.store(n_, std::memory_order_relaxed);  // stop handing out work
      }
    }
  }

  static void pause() {
#if defined(__x86_64__) || defined(__i386__)
    _mm_pause();
#else
    std::this_thread::yield();
#endif
  }

  void worker_loop(int w) {
    current() = this;
    std::uint64_t seen = 0;
    for (;;) {
      for (int k = 0; k < kSpinPauses && generation_.load(std::memory_order_acquire) == seen &&
                      !stop_.load(std::memory_order_relaxed);
           ++k)
        pause();
      {
        std::unique_lock<std::mutex> lk(m_);
        if (!stop_ && generation_.load(std::memory_order_relaxed) == seen) {
          ++sleepers_;
          cv_work_.wait(
              lk, [&] { return stop_ || generation_.load(std::memory_order_relaxed) != seen; });
          --sleepers_;
        }
        if (stop_) return;
        seen = generation_.load(std::memory_order_relaxed);
      }
      run_indices(w);
      if (busy_.fetch_sub(1, std::memory_order_acq_rel) == 1) {
        std::lock_guard<std::mutex> lk(m_);  // the caller checks busy_ and sleeps under m_
        if (caller_sleeps_) cv_done_.notify_one();
      }
    }
  }

  static constexpr int kSpinPauses = 4096;  // ~50–100 µs

  int size_ = 1;
  std::vector<std::thread> workers_;
  std::mutex call_m_;  // one parallel_for at a time
  std::mutex m_;
  std::condition_variable cv_work_, cv_done_;
  std::function<void(std::size_t, int)>* task_ = nullptr;
  std::size_t n_ = 0;
  std::atomic<std::size_t> next_{0};
  std::exception_ptr error_;
  std::atomic<int> busy_{0};                  // workers still running the current call
  std::atomic<std::uint64_t> generation_{0};  // bumped (under m_) by every call
  int sleepers_ = 0;                          // workers blocked on cv_work_ (under m_)
  bool caller_sleeps_ = false;                // the caller blocked on cv_done_ (under m_)
  std::atomic<bool> stop_{false};             // set under m_; read by spinning workers too
};

}  // namespace mpcmpnet
