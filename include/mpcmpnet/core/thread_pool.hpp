#pragma once
// A small persistent thread pool. The workers are created once, in the constructor; each
// parallel_for(n, fn) hands out the indices 0..n−1 dynamically to the workers and the calling
// thread, and blocks until every index has run. No thread is created per call.
//
// worker_index is in [0, size()): 0 is the calling thread, 1..size()−1 the pool's threads, so a
// caller can keep one scratch buffer per worker index. Results must not depend on which worker
// ran an index (derive per-index random streams from the index, never from the worker).
//
// parallel_for calls are serialised (one at a time per pool); calling parallel_for from inside
// fn on the same pool is not supported (it would deadlock) and throws instead. The first
// exception thrown by fn is rethrown in the caller after every claimed index has finished.
//
// The caller waits for the indices, never for the workers: an index is claimed with a
// compare-and-swap on (call number, next index), so a worker that wakes late — its core busy
// with another process — finds the call over and claims nothing, and the caller, having run
// the indices itself, does not wait for it. A busy machine then costs the parallel speed-up,
// not a multiple of the single-thread time. Waiting spins briefly before it sleeps: the
// planners call parallel_for every few hundred microseconds, and each futex sleep and wake-up
// costs tens of microseconds on a VM. Workers spin for about kSpinPauses pause instructions
// after a call, then sleep on the condition variable; the caller is woken only if it sleeps.
// A caller kept waiting by a preempted worker runs the next calls alone for a while
// (note_wait), so a planner on two threads on a busy machine is not slower than on one.
#include <algorithm>
#include <atomic>
#include <chrono>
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
    if (n >= kIndexMask) throw std::length_error("ThreadPool::parallel_for: too many indices");
    std::lock_guard<std::mutex> call_lock(call_m_);
    if (size_ == 1 || n == 1 || inline_calls_ > 0) {
      if (inline_calls_ > 0) --inline_calls_;
      CallGuard g(this);
      for (std::size_t i = 0; i < n; ++i) fn(i, 0);
      return;
    }
    std::function<void(std::size_t, int)> task = [&fn](std::size_t i, int w) { fn(i, w); };
    bool wake;
    std::uint64_t call;
    {
      std::lock_guard<std::mutex> lk(m_);
      // First the new call number with nothing to claim, so that a worker still holding the
      // last call's (call, index) cannot claim with this call's n_; then the fields; then
      // index 0, which publishes them. n_ is stored with release and loaded with acquire, so a
      // worker that sees this call's n_ also sees the invalidation and its stale claim fails.
      call = (work_.load(std::memory_order_relaxed) >> kIndexBits) + 1;
      work_.store((call << kIndexBits) | kIndexMask, std::memory_order_relaxed);
      task_ = &task;
      n_.store(n, std::memory_order_release);
      done_.store(0, std::memory_order_relaxed);
      cancel_.store(false, std::memory_order_relaxed);
      error_ = nullptr;
      work_.store(call << kIndexBits, std::memory_order_release);
      wake = sleepers_ > 0;  // sleepers_ changes only under m_
    }
    if (wake) cv_work_.notify_all();
    const auto t0 = Clock::now();
    {
      CallGuard g(this);
      run_indices(call, 0);
    }
    const auto t1 = Clock::now();
    for (int k = 0; k < kSpinPauses && done_.load(std::memory_order_acquire) != n; ++k) pause();
    std::unique_lock<std::mutex> lk(m_);
    if (done_.load(std::memory_order_acquire) != n) {
      caller_sleeps_ = true;
      cv_done_.wait(lk, [&] { return done_.load(std::memory_order_acquire) == n; });
      caller_sleeps_ = false;
    }
    task_ = nullptr;
    note_wait(t1 - t0, Clock::now() - t1);
    if (error_) {
      std::exception_ptr e = error_;
      error_ = nullptr;
      std::rethrow_exception(e);
    }
  }

 private:
  using Clock = std::chrono::steady_clock;

  // Straggler back-off. A worker preempted by another process in the middle of an index keeps
  // the caller waiting for a time slice (milliseconds) while the call's own work takes
  // microseconds. When the caller waited that long, and longer than it worked, the next
  // inline_backoff_ calls run on the caller alone (the workers sleep meanwhile), doubling up to
  // kMaxBackoff while it recurs and halving after each call that did not straggle. Results never
  // depend on which thread ran an index, so this changes timing only.
  void note_wait(Clock::duration own, Clock::duration wait) {
    if (wait > kStragglerWait && wait > 2 * own)
      back_off();
    else
      inline_backoff_ = std::max(inline_backoff_ / 2, kMinBackoff);
  }
  void back_off() {
    inline_calls_ = inline_backoff_;
    inline_backoff_ = std::min(inline_backoff_ * 2, kMaxBackoff);
  }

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

  // Claims and runs indices of call number `call` until none is left. A claim succeeds only
  // while that call is the current one, so task_ is alive while a claimed index runs (the
  // caller returns only once every index is done). After an exception the remaining indices
  // are claimed and counted without running.
  void run_indices(std::uint64_t call, int w) {
    std::uint64_t cur = work_.load(std::memory_order_acquire);
    for (;;) {
      if ((cur >> kIndexBits) != call) return;
      const std::size_t i = static_cast<std::size_t>(cur & kIndexMask);
      const std::size_t n = n_.load(std::memory_order_acquire);
      if (i >= n) return;
      if (!work_.compare_exchange_weak(cur, cur + 1, std::memory_order_acq_rel,
                                       std::memory_order_acquire))
        continue;
      if (!cancel_.load(std::memory_order_relaxed)) {
        try {
          (*task_)(i, w);
        } catch (...) {
          std::lock_guard<std::mutex> lk(m_);
          if (!error_) error_ = std::current_exception();
          cancel_.store(true, std::memory_order_relaxed);
        }
      }
      if (done_.fetch_add(1, std::memory_order_acq_rel) + 1 == n) {
        std::lock_guard<std::mutex> lk(m_);  // the caller checks done_ and sleeps under m_
        if (caller_sleeps_) cv_done_.notify_one();
      }
      cur = work_.load(std::memory_order_acquire);
    }
  }

  static void pause() {
#if defined(__x86_64__) || defined(__i386__)
    _mm_pause();
#else
    std::this_thread::yield();
#endif
  }

  std::uint64_t current_call() const {
    return work_.load(std::memory_order_acquire) >> kIndexBits;
  }

  void worker_loop(int w) {
    current() = this;
    std::uint64_t seen = 0;
    for (;;) {
      for (int k = 0;
           k < kSpinPauses && current_call() == seen && !stop_.load(std::memory_order_relaxed); ++k)
        pause();
      {
        std::unique_lock<std::mutex> lk(m_);
        if (!stop_ && current_call() == seen) {
          ++sleepers_;
          cv_work_.wait(lk, [&] { return stop_ || current_call() != seen; });
          --sleepers_;
        }
        if (stop_) return;
        seen = current_call();
      }
      run_indices(seen, w);
    }
  }

  static constexpr int kIndexBits = 32;
  static constexpr std::uint64_t kIndexMask = (std::uint64_t{1} << kIndexBits) - 1;
  static constexpr int kSpinPauses = 4096;  // ~50–100 µs
  static constexpr auto kStragglerWait = std::chrono::microseconds(500);
  static constexpr int kMinBackoff = 16, kMaxBackoff = 4096;

  int size_ = 1;
  std::vector<std::thread> workers_;
  std::mutex call_m_;  // one parallel_for at a time
  std::mutex m_;
  std::condition_variable cv_work_, cv_done_;
  std::function<void(std::size_t, int)>* task_ = nullptr;
  std::atomic<std::size_t> n_{0};
  std::atomic<std::uint64_t> work_{0};  // (call number << kIndexBits) | next index
  std::atomic<std::size_t> done_{0};    // indices of the current call finished (or cancelled)
  std::atomic<bool> cancel_{false};     // an index threw: the rest are counted, not run
  std::exception_ptr error_;
  int sleepers_ = 0;                  // workers blocked on cv_work_ (under m_)
  bool caller_sleeps_ = false;        // the caller blocked on cv_done_ (under m_)
  int inline_calls_ = 0;              // calls left to run on the caller alone (under call_m_)
  int inline_backoff_ = kMinBackoff;  // the next back-off's length (under call_m_)
  std::atomic<bool> stop_{false};     // set under m_; read by spinning workers too
};

}  // namespace mpcmpnet
