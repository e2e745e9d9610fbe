#include "log.h"

#include <atomic>
#include <cstdio>
#include <mutex>

#include "job.h"

namespace hoidini::server {

namespace {

std::atomic<int> g_level{1};
std::mutex g_mutex;

int rank(const std::string& level) {
  if (level == "debug") return 0;
  if (level == "info") return 1;
  if (level == "warning") return 2;
  if (level == "error") return 3;
  return -1;
}

}  // namespace

bool valid_log_level(const std::string& level) { return rank(level) >= 0; }

void set_log_level(const std::string& level) { g_level = std::max(0, rank(level)); }

void log_event(const std::string& level, nlohmann::json fields) {
  if (rank(level) < g_level.load()) return;
  nlohmann::json line = {{"time", rfc3339(Clock::now())}, {"level", level}};
  line.update(fields);
  const std::string text = line.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
  std::lock_guard lock(g_mutex);
  std::fwrite(text.data(), 1, text.size(), stderr);
  std::fflush(stderr);
}

}  // namespace hoidini::server
