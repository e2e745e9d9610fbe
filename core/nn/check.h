// Always-on checks that throw hoidini::Error with a message naming what was wrong.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace hoidini {

// The one exception type the library throws for bad input, bad files and broken invariants.
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {
template <class... Args>
std::string concat(const Args&... args) {
  std::ostringstream os;
  (os << ... << args);
  return os.str();
}
[[noreturn]] void check_failed(const char* expr, const char* file, int line, const std::string& msg);
}  // namespace detail

}  // namespace hoidini

// HOI_CHECK(cond, "message parts", value, ...): throws hoidini::Error("message parts value ...").
#define HOI_CHECK(cond, ...)                                                                              \
  do {                                                                                                    \
    if (!(cond)) [[unlikely]]                                                                             \
      ::hoidini::detail::check_failed(#cond, __FILE__, __LINE__, ::hoidini::detail::concat(__VA_ARGS__)); \
  } while (0)

// Throws unconditionally; for errors found by logic rather than a single condition.
#define HOI_FAIL(...) \
  ::hoidini::detail::check_failed(nullptr, __FILE__, __LINE__, ::hoidini::detail::concat(__VA_ARGS__))
