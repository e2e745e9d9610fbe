// The subcommands of `hoidini` (tools/hoidini.cpp dispatches to them). Each takes the words after
// its name and returns the process's exit status: 0 success, 1 a failure (one line on stderr), 2 a
// usage error, 130 stopped by Ctrl-C; some commands add their own (synthesize: 3 a quality gate).
#pragma once

#include <string>
#include <vector>

namespace hoidini::cli {

using Words = std::vector<std::string>;

int info_command(const Words& args);
int demo_animation_command(const Words& args);
int generate_command(const Words& args);
int eval_command(const Words& args);
int train_command(const Words& args);
int train_classifier_command(const Words& args);
int grab_import_command(const Words& args);
int synthesize_command(const Words& args);

// The error's text on one line (some errors list several problems).
std::string one_line(std::string text);
// Prints "hoidini <command>: <why, on one line>" on stderr and returns `code`.
int failure(const std::string& command, const std::string& why, int code = 1);

}  // namespace hoidini::cli
