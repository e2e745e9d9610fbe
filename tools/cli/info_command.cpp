// `hoidini info --model FILE`: a model file described as JSON (config, parameter counts, provenance).
#include <cstdio>

#include "commands.h"
#include "args.h"
#include "model_summary.h"
#include "nn/model_file.h"

namespace hoidini::cli {

int info_command(const Words& words) {
  std::string model;
  Args args("usage: hoidini info --model FILE");
  args.option("--model", model, "FILE", "the model file to describe");
  const auto check = [&] {
    if (model.empty()) throw UsageError("--model FILE is required");
  };
  if (const std::optional<int> code = parse_command(args, words, "info", check)) return *code;
  try {
    std::printf("%s\n", api::summarize_model(nn::read_model(model)).dump(2).c_str());
    return 0;
  } catch (const std::exception& e) {
    return failure("info", e.what());
  }
}

}  // namespace hoidini::cli
