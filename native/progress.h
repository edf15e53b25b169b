// Progress reporting and cancellation shared by the long-running stages.
#pragma once

#include <functional>
#include <stdexcept>
#include <string>

namespace light_transfer {

/// Thrown when a progress callback asks to stop; the run leaves no partial result behind.
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("cancelled by the caller") {}
};

/// Called between chunks of work with the fraction done in [0, 1] and the stage name.
/// Returning false cancels the run (the stage throws Cancelled).  An empty function never
/// cancels.  The callback may be called from any thread, but never from two at once.
using ProgressCallback = std::function<bool(double fraction, const std::string& stage)>;

/// Reports progress and throws Cancelled when the callback asks to stop.
inline void report_progress(const ProgressCallback& progress, double fraction,
                            const std::string& stage) {
  if (progress && !progress(fraction, stage)) throw Cancelled();
}

}  // namespace light_transfer
