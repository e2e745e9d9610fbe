// What `hoidini generate` and `hoidini eval` share on the command line: the DNO options, the
// --goal syntax, and field violations in the command line's words.
#pragma once

#include <string>
#include <vector>

#include "args.h"
#include "errors.h"
#include "generation_request.h"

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

}  // namespace hoidini::cli
