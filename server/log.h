// The server's log: one JSON object per line on stderr ({"time", "level", "event", ...}), written
// whole under a lock so that lines of different threads never interleave. Callers never put a
// prompt's text or an API key in an entry at "info" or above.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

namespace hoidini::server {

// "debug" < "info" < "warning" < "error"; entries below the level are dropped.
void set_log_level(const std::string& level);
bool valid_log_level(const std::string& level);
// `fields` is an object; time and level are added.
void log_event(const std::string& level, nlohmann::json fields);

}  // namespace hoidini::server
