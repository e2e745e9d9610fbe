#include "commands.h"

#include <cstdio>

namespace hoidini::cli {

std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

int failure(const std::string& command, const std::string& why, int code) {
  std::fprintf(stderr, "hoidini %s: %s\n", command.c_str(), one_line(why).c_str());
  return code;
}

}  // namespace hoidini::cli
