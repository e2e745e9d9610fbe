#include "nn/check.h"

namespace hoidini::detail {

void check_failed(const char* expr, const char* file, int line, const std::string& msg) {
  // The message is for the user; the location helps when the message alone is not enough.
  std::string what = msg.empty() ? std::string("check failed: ") + (expr ? expr : "") : msg;
#ifndef NDEBUG
  what += concat(" [", file, ":", line, "]");
#else
  (void)file;
  (void)line;
#endif
  throw Error(what);
}

}  // namespace hoidini::detail
