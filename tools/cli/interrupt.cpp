#include "interrupt.h"

#include <atomic>
#include <csignal>

namespace hoidini::cli {

namespace {
std::atomic<api::CancelToken*> g_token{nullptr};
// The first Ctrl-C cancels; the default comes back, so a second one ends the process at once.
extern "C" void on_interrupt(int) {
  if (api::CancelToken* t = g_token.load()) t->cancel();
  std::signal(SIGINT, SIG_DFL);
}
}  // namespace

InterruptScope::InterruptScope(api::CancelToken& token) {
  g_token = &token;
  previous_ = std::signal(SIGINT, on_interrupt);
}

InterruptScope::~InterruptScope() {
  std::signal(SIGINT, previous_);
  g_token = nullptr;
}

}  // namespace hoidini::cli
