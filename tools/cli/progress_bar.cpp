#include "progress_bar.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace hoidini::cli {

std::string format_duration(double seconds) {
  const auto s = static_cast<int64_t>(std::llround(std::max(0.0, seconds)));
  char buf[32];
  if (s >= 3600)
    std::snprintf(buf, sizeof buf, "%lld:%02lld:%02lld", static_cast<long long>(s / 3600),
                  static_cast<long long>(s / 60 % 60), static_cast<long long>(s % 60));
  else
    std::snprintf(buf, sizeof buf, "%lld:%02lld", static_cast<long long>(s / 60),
                  static_cast<long long>(s % 60));
  return buf;
}

ProgressBar::ProgressBar(std::string label, int64_t total, std::string unit, std::FILE* out)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(std::max<int64_t>(total, 1)),
      out_(out),
      tty_(isatty(fileno(out)) != 0) {}

void ProgressBar::update(int64_t done, double seconds_per_item, const std::string& note,
                         std::optional<Work> work) {
  done_ = done;
  per_item_ = seconds_per_item;
  work_ = work;
  note_ = note;
  const auto now = std::chrono::steady_clock::now();
  const double since = std::chrono::duration<double>(now - last_).count();
  if (drawn_ && since < (tty_ ? 0.2 : 30.0) && done < total_) return;
  last_ = now;
  draw();
}

void ProgressBar::print(const std::string& line) {
  if (open_) std::fputc('\n', out_);
  open_ = false;
  std::fprintf(out_, "%s\n", line.c_str());
  std::fflush(out_);
  drawn_ = false;
}

void ProgressBar::finish() {
  if (shown_ != done_) draw();
  if (open_) std::fputc('\n', out_);
  open_ = false;
  std::fflush(out_);
}

void ProgressBar::draw() {
  constexpr int kWidth = 30;
  const double frac = std::clamp(
      work_ ? work_->fraction : static_cast<double>(done_) / static_cast<double>(total_), 0.0, 1.0);
  const int filled = static_cast<int>(frac * kWidth);
  const std::string bar = std::string(filled, '#') + std::string(kWidth - filled, '.');
  const double eta = work_ ? work_->eta_s : per_item_ * static_cast<double>(total_ - done_);
  char line[256];
  std::snprintf(line, sizeof line, "%s [%s] %lld/%lld %3.0f%% %.2f s/%s ETA %s", label_.c_str(), bar.c_str(),
                static_cast<long long>(done_), static_cast<long long>(total_), 100 * frac, per_item_,
                unit_.c_str(), std::isfinite(eta) ? format_duration(eta).c_str() : "-");
  std::fprintf(out_, tty_ ? "\r\033[K%s %s" : "%s %s\n", line, note_.c_str());
  std::fflush(out_);
  drawn_ = true;
  open_ = tty_;
  shown_ = done_;
}

std::string progress_note(const api::JobProgress& p) {
  std::string note = std::string(dno::phase_name(p.phase)) + " seg " + std::to_string(p.segment + 1) + "/" +
                     std::to_string(p.segments) + " step " + std::to_string(p.step) + "/" + std::to_string(p.steps);
  if (!p.loss.empty()) {
    double mean = 0;
    for (double l : p.loss) mean += l / double(p.loss.size());
    char buf[32];
    std::snprintf(buf, sizeof buf, " loss %.4g", mean);
    note += buf;
  }
  return note;
}

void JobProgressBar::operator()(const api::JobProgress& p) {
  if (!bar_) bar_ = std::make_unique<ProgressBar>(label_, p.total, "step");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  // The share and the ETA from the work (the steps weighted by their cost, not the steps: phase 3's
  // are cheap), the ETA at the rate since the first step (the time before it, preparing the job, is
  // no step's).
  if (!first_) first_ = {std::chrono::steady_clock::now(), p.work};
  const double since =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - first_->first).count();
  ProgressBar::Work work{p.work_total > 0 ? p.work / p.work_total : 0, std::nan("")};
  if (p.work > first_->second) work.eta_s = since * (p.work_total - p.work) / (p.work - first_->second);
  bar_->update(p.done, p.done > 0 ? seconds / double(p.done) : 0, progress_note(p), work);
  if (p.done == p.total) bar_->finish();
}

}  // namespace hoidini::cli
