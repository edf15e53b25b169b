// A call into a library that has no progress hook (CGAL's max-flow, its soup orientation, its
// Delaunay triangulation), made cancellable by running it on a thread of its own: the caller
// polls the stage's CancelFlag while it waits and, on a cancel, returns at once, leaving the
// thread to finish and free what it owns.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <type_traits>
#include <utility>

#include "detail/cancel_flag.h"

namespace light_transfer::detail {

/// Calls still running on their own thread after their caller was cancelled (for tests).
inline std::atomic<int>& abandoned_calls() {
  static std::atomic<int> count{0};
  return count;
}

/// Runs `work()` and returns its result; `cancel` is ticked at `fraction` about every 10 ms while
/// it runs.  With an empty callback behind `cancel` (nothing can cancel) `work` runs on the
/// calling thread.  Otherwise it runs on a new thread, and when the flag says stop the caller
/// throws Cancelled (or the callback's exception) within one tick, while the thread goes on to
/// the end of `work` and then frees it: `work` must own everything it touches (capture by value
/// or by shared_ptr, never by reference to the caller's stack) and must not call the callback.
/// The CPU it still spends is that of one call of the library (seconds at most; each caller
/// says which call).  An exception thrown by `work` is rethrown by the caller.
/// `work` may instead take a `const std::atomic<bool>& abandoned`, set once its caller has
/// returned: a call that can look at it now and then (a reader's container growing) stops early
/// and frees its memory sooner.  It stays false while the caller waits.
/// @tparam Work  a callable returning a default-constructible, movable value.
template <class Work>
auto abandonable_call(CancelFlag& cancel, double fraction, Work work) {
  constexpr bool kTakesFlag = std::is_invocable_v<Work&, const std::atomic<bool>&>;
  auto run = [](Work& w, const std::atomic<bool>& abandoned) {
    if constexpr (kTakesFlag) {
      return w(abandoned);
    } else {
      (void)abandoned;
      return w();
    }
  };
  using Result = decltype(run(work, std::declval<const std::atomic<bool>&>()));
  if (!cancel.can_cancel()) {
    const std::atomic<bool> never{false};
    return run(work, never);
  }
  cancel.throw_if_cancelled();
  struct Shared {
    std::mutex mutex;
    std::condition_variable done_cv;
    bool done = false;
    bool abandoned = false;
    std::atomic<bool> abandoned_flag{false};  // `abandoned`, for the work to read without the lock
    std::optional<Result> result;
    std::exception_ptr error;
  };
  auto shared = std::make_shared<Shared>();
  std::thread([shared, run, work = std::move(work)]() mutable {
    std::optional<Result> result;
    std::exception_ptr error;
    try {
      result.emplace(run(work, shared->abandoned_flag));
    } catch (...) {
      error = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(shared->mutex);
    shared->result = std::move(result);
    shared->error = error;
    shared->done = true;
    if (shared->abandoned) abandoned_calls().fetch_sub(1);
    shared->done_cv.notify_all();
  }).detach();
  std::unique_lock<std::mutex> lock(shared->mutex);
  while (!shared->done_cv.wait_for(lock, std::chrono::milliseconds(10),
                                   [&] { return shared->done; })) {
    lock.unlock();
    try {
      cancel.tick(fraction);
    } catch (...) {
      lock.lock();
      if (!shared->done) {
        shared->abandoned = true;
        shared->abandoned_flag.store(true, std::memory_order_relaxed);
        abandoned_calls().fetch_add(1);
      }
      throw;
    }
    lock.lock();
  }
  if (shared->error) std::rethrow_exception(shared->error);
  return std::move(*shared->result);
}

}  // namespace light_transfer::detail
