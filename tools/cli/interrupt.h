// Ctrl-C (SIGINT) cancels a CancelToken for the life of the scope (one scope at a time); a second
// Ctrl-C ends the process; the previous handler comes back when the scope ends. The token is
// lock-free, so the handler is signal-safe.
#pragma once

#include "cancel_token.h"

namespace hoidini::cli {

class InterruptScope {
 public:
  explicit InterruptScope(api::CancelToken& token);
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

 private:
  void (*previous_)(int);
};

}  // namespace hoidini::cli
