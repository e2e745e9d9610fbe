// hoidini: the offline command line. Subcommands arrive with their issues (generate, train, eval);
// for now it inspects model files.
//
//   hoidini info --model FILE      describe a model file as JSON
#include <cstdio>
#include <cstring>
#include <string>

#include "model_summary.h"

namespace {

constexpr const char* kUsage =
    "usage: hoidini <command> [options]\n"
    "commands:\n"
    "  info --model FILE   describe a CPHOI model file (config, parameter counts, provenance) as JSON\n";

int info(int argc, char** argv) {
  std::string model;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--model") == 0 && i + 1 < argc) {
      model = argv[++i];
    } else {
      std::fprintf(stderr, "hoidini info: unknown or incomplete option '%s'\n%s", argv[i], kUsage);
      return 2;
    }
  }
  if (model.empty()) {
    std::fprintf(stderr, "hoidini info: --model FILE is required\n");
    return 2;
  }
  std::printf("%s\n", hoidini::api::summarize_model(hoidini::nn::read_model(model)).dump(2).c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    std::fprintf(argc < 2 ? stderr : stdout, "%s", kUsage);
    return argc < 2 ? 2 : 0;
  }
  try {
    if (std::strcmp(argv[1], "info") == 0) return info(argc - 2, argv + 2);
    std::fprintf(stderr, "hoidini: unknown command '%s'\n%s", argv[1], kUsage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hoidini: %s\n", e.what());
    return 1;
  }
}
