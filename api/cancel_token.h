// A job's cancellation flag: set by anyone (a signal handler, an HTTP thread), read by the job
// before every step. Lock-free, so cancel() is async-signal-safe.
#pragma once

#include <atomic>

namespace hoidini::api {

class CancelToken {
 public:
  void cancel() noexcept { flag_.store(true, std::memory_order_relaxed); }
  bool cancelled() const noexcept { return flag_.load(std::memory_order_relaxed); }

 private:
  std::atomic<bool> flag_{false};
};

}  // namespace hoidini::api
