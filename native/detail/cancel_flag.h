// Cancellation shared by the threads of one stage: a cheap "stop" flag and a throttled,
// serialised progress callback (OpenVDB's interrupter, made safe for TBB workers).
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <exception>
#include <mutex>
#include <string>
#include <utility>

#include "progress.h"

namespace light_transfer::detail {

/// Least time between two callback calls from CancelFlag::poll, seconds: a cancel is seen within
/// this interval plus the longest stretch of work between two polls (kept well under 0.1 s).
constexpr double kPollInterval = 0.05;

/// Wraps the progress callback of a stage for the loops of all its threads.
///
/// poll() may be called from any thread as often as a loop likes: it reads one atomic and the
/// steady clock, and calls the callback at most once per kPollInterval, never from two threads
/// at once (a thread that finds another one inside the callback goes on).  Once the callback
/// has returned false (or thrown), cancelled() is true for every thread, which should then
/// leave its loop; the calling thread then calls check() or throw_if_cancelled(), which throw
/// Cancelled (or the callback's own exception) once the workers are done.  Nothing is thrown
/// from inside a TBB loop.  A flag made from an empty callback never cancels and costs one
/// branch per poll.
class CancelFlag {
 public:
  /// @param progress  the stage's callback (may be empty); kept by reference.
  /// @param stage     stage name passed to the callback.
  /// @param from, to  poll(f) reports from + (to - from) * f.
  CancelFlag(const ProgressCallback& progress, std::string stage, double from = 0.0,
             double to = 1.0)
      : progress_(progress), stage_(std::move(stage)), from_(from), to_(to) {
    next_.store(now_ns() + interval_ns(), std::memory_order_relaxed);
  }
  CancelFlag(const CancelFlag&) = delete;
  CancelFlag& operator=(const CancelFlag&) = delete;

  /// False for a flag made from an empty callback, which never cancels.
  bool can_cancel() const noexcept { return static_cast<bool>(progress_); }

  /// True once the callback asked to stop or threw.  One relaxed atomic load.
  bool cancelled() const noexcept { return cancelled_.load(std::memory_order_relaxed); }

  /// From any thread: calls the callback if kPollInterval has passed since the last call and no
  /// other thread is inside it.  Never throws.  @return false when the stage should stop.
  bool poll(double fraction) noexcept {
    if (!progress_) return true;
    if (cancelled()) return false;
    const std::int64_t t = now_ns();
    if (t < next_.load(std::memory_order_relaxed)) return true;
    std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
    if (!lock.owns_lock()) return !cancelled();
    next_.store(t + interval_ns(), std::memory_order_relaxed);
    call(fraction);
    return !cancelled();
  }

  /// From the calling thread (outside parallel loops): calls the callback now, then throws
  /// Cancelled, or the exception the callback threw, if the stage should stop.
  void check(double fraction) {
    if (progress_ && !cancelled()) {
      std::lock_guard<std::mutex> lock(mutex_);
      next_.store(now_ns() + interval_ns(), std::memory_order_relaxed);
      call(fraction);
    }
    throw_if_cancelled();
  }

  /// From the calling thread, in a serial loop: poll(), then throw_if_cancelled().
  void tick(double fraction) {
    if (!poll(fraction)) throw_if_cancelled();
  }

  /// Throws Cancelled, or the callback's exception, if the stage should stop; calls nothing.
  void throw_if_cancelled() const {
    if (!cancelled()) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (error_) std::rethrow_exception(error_);
    throw Cancelled();
  }

  /// A callback for a sub-stage run by this stage (e.g. from one of its worker threads): reports
  /// through this flag, so that the caller's callback stays serialised, and maps the sub-stage's
  /// fraction f to from + (to - from) * (lo + (hi - lo) * f).  Valid while this flag lives.
  ProgressCallback sub(double lo = 0.0, double hi = 1.0) {
    if (!progress_) return {};
    return [this, lo, hi](double f, const std::string& stage) {
      if (cancelled()) return false;
      std::lock_guard<std::mutex> lock(mutex_);
      next_.store(now_ns() + interval_ns(), std::memory_order_relaxed);
      call(lo + (hi - lo) * f, stage);
      return !cancelled();
    };
  }

 private:
  static std::int64_t now_ns() noexcept {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(
               std::chrono::steady_clock::now().time_since_epoch())
        .count();
  }
  static constexpr std::int64_t interval_ns() noexcept {
    return static_cast<std::int64_t>(kPollInterval * 1e9);
  }

  /// Under mutex_.
  void call(double fraction) noexcept { call(fraction, stage_); }
  void call(double fraction, const std::string& stage) noexcept {
    if (cancelled()) return;
    try {
      if (!progress_(from_ + (to_ - from_) * fraction, stage))
        cancelled_.store(true, std::memory_order_relaxed);
    } catch (...) {
      error_ = std::current_exception();
      cancelled_.store(true, std::memory_order_relaxed);
    }
  }

  const ProgressCallback& progress_;
  const std::string stage_;
  const double from_, to_;
  std::atomic<bool> cancelled_{false};
  std::atomic<std::int64_t> next_{0};
  mutable std::mutex mutex_;
  std::exception_ptr error_;
};

}  // namespace light_transfer::detail
