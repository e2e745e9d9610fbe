// A one-line progress bar with rate and ETA for long commands, on stderr, and the bar of a
// generation job fed by its hooks. On a terminal it redraws
// in place (at most 5 times a second); otherwise (a log file) it prints a line every 30 seconds, so
// logs stay short.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "generator.h"

namespace hoidini::cli {

class ProgressBar {
 public:
  // unit names one item in the rate ("s/step").
  ProgressBar(std::string label, int64_t total, std::string unit = "item", std::FILE* out = stderr);
  // Where the items cost unequally: the share of the work done and the seconds left (NaN: not known
  // yet), shown instead of done / total and the rate's ETA.
  struct Work {
    double fraction = 0, eta_s = 0;
  };
  // done of total finished; seconds_per_item estimates the ETA unless `work` is given; note is shown
  // after the figures.
  void update(int64_t done, double seconds_per_item, const std::string& note = "",
              std::optional<Work> work = std::nullopt);
  // A notice on its own line (the bar is redrawn below it by the next update).
  void print(const std::string& line);
  // Ends the bar's line, drawing the last state if it was not shown yet.
  void finish();

 private:
  void draw();

  std::string label_, unit_, note_;
  int64_t total_, done_ = 0;
  double per_item_ = 0;
  std::optional<Work> work_;
  std::FILE* out_;
  bool tty_;
  std::chrono::steady_clock::time_point last_{};
  bool drawn_ = false;
  bool open_ = false;   // a terminal line without its newline yet
  int64_t shown_ = -1;  // done_ at the last draw
};

// A progress bar fed by a job's hooks: the note names the phase, segment, step and mean loss
// ("phase1 seg 1/2 step 3/200 loss 0.0123").
class JobProgressBar {
 public:
  explicit JobProgressBar(std::string label) : label_(std::move(label)) {}
  void operator()(const api::JobProgress& p);

 private:
  std::string label_;
  std::unique_ptr<ProgressBar> bar_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::optional<std::pair<std::chrono::steady_clock::time_point, double>> first_;  // time, work at step 1
};

// The note of one step, as the bar shows it.
std::string progress_note(const api::JobProgress& p);

// "1:02:03" or "2:03".
std::string format_duration(double seconds);

}  // namespace hoidini::cli
