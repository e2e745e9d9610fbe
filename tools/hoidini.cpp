// hoidini: the offline command line. Each subcommand (tools/cli/commands.h) maps its options onto
// the job layer (api/) and prints in its own words.
//
//   hoidini info --model FILE      describe a model file as JSON
//   hoidini demo-animation ...     reach, grasp, lift and put back a library object (GLB + JSON)
//   hoidini generate ...           prompt + object -> animations (GLB + JSON), through api::Generator
//   hoidini eval ...               the generation modes on held-out sequences against the data
//   hoidini train ...              train a model on an interaction dataset
//   hoidini train-classifier ...   train the action classifier of the realism metrics
//   hoidini grab-import ...        flattened GRAB sequences + a user's SMPL-X model -> a dataset
//   hoidini synthesize ...         the synthetic HOI dataset (docs/synthetic_data.md)
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "cli/commands.h"

namespace {

constexpr const char* kUsage =
    "usage: hoidini <command> [options]      ('hoidini <command> --help' lists a command's options)\n"
    "commands:\n"
    "  info --model FILE   describe a CPHOI model file (config, parameter counts, provenance) as JSON\n"
    "  demo-animation --object NAME --out FILE.glb [--json FILE.json] [--frames N] [--hand left|right]\n"
    "                      the built-in body reaches for a library object on the table, grasps it, lifts\n"
    "                      it 21 cm, puts it back and returns to rest; prints the motion's metrics as JSON\n"
    "  generate --prompt TEXT --object PATH|NAME --out DIR [options]\n"
    "                      sample the CPHOI model (DDIM, classifier-free guidance, autoregressive) with\n"
    "                      the two-phase noise optimisation; writes DIR/sample_<k>.json and .glb\n"
    "  eval --data DIR --out DIR [options]\n"
    "                      the generation modes on a dataset's held-out sequences against the data's own\n"
    "                      figures (the paper's Table 1)\n"
    "  train --data DIR --out DIR [--preset tiny|embedded] [--steps N] [--resume] [...]\n"
    "                      train a model on a dataset (docs/training.md); Ctrl-C stops with a\n"
    "                      checkpoint; --init MODEL fine-tunes a model file, --score MODEL scores one\n"
    "  train-classifier --data DIR --out FILE [--steps N] [--seed S]\n"
    "                      train the action classifier of the realism metrics (IRA, FID; docs/eval.md)\n"
    "  grab-import --grab DIR --smplx MODEL --out DATASET [options]\n"
    "                      GRAB sequences flattened by scripts/grab_flatten.py with a user's SMPL-X model\n"
    "                      as a dataset at 20 fps (docs/grab.md)\n"
    "  synthesize --out DIR [--per-pair N] [--seed S] [--objects A,B] [--actions A,B] [...]\n"
    "                      the synthetic training set (docs/synthetic_data.md); prints its summary and\n"
    "                      quality gates as JSON, exit 3 when a gate fails\n"
    "The data (model, body, objects) comes from <install prefix>/share/hoidini, or $HOIDINI_DATA_DIR.\n";

}  // namespace

int main(int argc, char** argv) {
  using namespace hoidini::cli;
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    std::fprintf(argc < 2 ? stderr : stdout, "%s", kUsage);
    return argc < 2 ? 2 : 0;
  }
  const std::string command = argv[1];
  const Words args(argv + 2, argv + argc);
  static const std::pair<const char*, int (*)(const Words&)> kCommands[] = {
      {"info", info_command},
      {"demo-animation", demo_animation_command},
      {"generate", generate_command},
      {"eval", eval_command},
      {"train", train_command},
      {"grab-import", grab_import_command},
      {"synthesize", synthesize_command},
      {"train-classifier", train_classifier_command}};
  for (const auto& [name, run] : kCommands)
    if (command == name) {
      try {
        return run(args);
      } catch (const std::exception& e) {
        return failure(name, e.what());
      }
    }
  std::fprintf(stderr, "hoidini: unknown command '%s'\n%s", argv[1], kUsage);
  return 2;
}
