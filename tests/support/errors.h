// Helpers of the tests that check error messages.
#pragma once

#include <functional>
#include <string>

#include "nn/check.h"

namespace hoidini::test {

// The message of the hoidini::Error that f throws, or "" when it throws none.
inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

inline bool contains(const std::string& s, const std::string& part) {
  return s.find(part) != std::string::npos;
}

}  // namespace hoidini::test
