// What `hoidini generate` and `hoidini eval` share on the command line: the DNO options, the
// --goal syntax, the progress bar of a job, and field violations in the command line's words.
#pragma once

#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "args.h"
#include "errors.h"
#include "generation_request.h"
#include "generator.h"
#include "progress_bar.h"

namespace hoidini::cli {

// --dno-steps, --dno-lr, --cg-scale, --contact-refit, --grasp-refine into `dno`.
void add_dno_options(Args& args, api::DnoRequest& dno);

// "FRAME:X,Y,Z[:QX,QY,QZ,QW]" -> a goal; returns "" or why the text is malformed.
std::string parse_goal(const std::string& text, api::GoalRequest& out);

// The flags the request's fields came from, for messages.
struct FlagNames {
  std::vector<std::string> goals;  // the --goal texts, in order
  std::string scene_file;          // the --scene file, if any
};
// A violation in the command line's words: "--frames must be in [1, 4000], got 0",
// "--dno-steps P2 must be ...", "--goal '500:0,0,1': frame is outside ...", "scene.json: table.size
// must have each side in [0.1, 5] m".
std::string flag_message(const api::FieldViolation& v, const FlagNames& names);
// All of them on one line, "; " between.
std::string flag_messages(const std::vector<api::FieldViolation>& violations, const FlagNames& names);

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
};

// The note of one step, as the bar shows it.
std::string progress_note(const api::JobProgress& p);

}  // namespace hoidini::cli
