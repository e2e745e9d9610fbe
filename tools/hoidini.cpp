// hoidini: the offline command line. Subcommands arrive with their issues (generate, train, eval);
// for now it inspects model files, makes the scripted demo animation and trains models.
//
//   hoidini info --model FILE      describe a model file as JSON
//   hoidini demo-animation ...     reach, grasp, lift and put back a library object (GLB + JSON)
//   hoidini train ...              train a model on an interaction dataset (api/train_command.h)
#include <charconv>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "demo_animation.h"
#include "model_summary.h"
#include "train_command.h"

namespace {

constexpr const char* kUsage =
    "usage: hoidini <command> [options]\n"
    "commands:\n"
    "  info --model FILE   describe a CPHOI model file (config, parameter counts, provenance) as JSON\n"
    "  demo-animation --object NAME --out FILE.glb [--json FILE.json] [--frames N] [--hand left|right]\n"
    "                      the built-in body reaches for a library object on the table, grasps it, lifts\n"
    "                      it 21 cm, puts it back and returns to rest; prints the motion's metrics as JSON\n"
    "  train --data DIR --out DIR [--preset tiny|embedded] [--steps N] [--batch B] [--seed S] [--lr X]\n"
    "        [--val-every N] [--checkpoint-every N] [--no-plot] [--resume]\n"
    "                      train a model on a dataset (docs/training.md); DIR gets checkpoint, log.csv,\n"
    "                      curves.png and model.safetensors; Ctrl-C stops with a checkpoint, --resume\n"
    "                      continues it\n";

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

int demo_animation(int argc, char** argv) {
  hoidini::api::DemoRequest req;
  for (int i = 0; i < argc; ++i) {
    const std::string opt = argv[i];
    if (i + 1 >= argc ||
        (opt != "--object" && opt != "--out" && opt != "--json" && opt != "--frames" && opt != "--hand")) {
      std::fprintf(stderr, "hoidini demo-animation: unknown or incomplete option '%s'\n", argv[i]);
      return 2;
    }
    const std::string value = argv[++i];
    if (opt == "--object") {
      req.object = value;
    } else if (opt == "--out") {
      req.glb_path = value;
    } else if (opt == "--json") {
      req.json_path = value;
    } else if (opt == "--frames") {
      int64_t n = 0;
      const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), n);
      if (ec != std::errc() || end != value.data() + value.size() || n < hoidini::data::kDemoMinFrames ||
          n > hoidini::data::kDemoMaxFrames) {
        std::fprintf(stderr,
                     "hoidini demo-animation: --frames must be an integer in [%lld, %lld], got '%s'\n",
                     static_cast<long long>(hoidini::data::kDemoMinFrames),
                     static_cast<long long>(hoidini::data::kDemoMaxFrames), value.c_str());
        return 2;
      }
      req.options.frames = n;
    } else if (value == "left" || value == "right") {
      req.options.side = value == "left" ? hoidini::body::Side::Left : hoidini::body::Side::Right;
    } else {
      std::fprintf(stderr, "hoidini demo-animation: --hand must be left or right, got '%s'\n", value.c_str());
      return 2;
    }
  }
  if (req.object.empty() || req.glb_path.empty()) {
    std::fprintf(stderr, "hoidini demo-animation: --object NAME and --out FILE.glb are required\n");
    return 2;
  }
  const nlohmann::json metrics = hoidini::api::run_demo_animation(req);
  std::printf("%s\n", metrics.dump(2).c_str());
  return 0;
}

int train(int argc, char** argv) {
  hoidini::api::TrainRequest req;
  try {
    req = hoidini::api::parse_train_args(std::vector<std::string>(argv, argv + argc));
  } catch (const hoidini::Error& e) {
    std::fprintf(stderr, "hoidini train: %s\n", e.what());
    return 2;
  }
  return hoidini::api::run_train(req) ? 0 : 130;  // 130: stopped by Ctrl-C, as a shell reports it
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    std::fprintf(argc < 2 ? stderr : stdout, "%s", kUsage);
    return argc < 2 ? 2 : 0;
  }
  try {
    if (std::strcmp(argv[1], "info") == 0) return info(argc - 2, argv + 2);
    if (std::strcmp(argv[1], "demo-animation") == 0) return demo_animation(argc - 2, argv + 2);
    if (std::strcmp(argv[1], "train") == 0) return train(argc - 2, argv + 2);
    std::fprintf(stderr, "hoidini: unknown command '%s'\n%s", argv[1], kUsage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hoidini: %s\n", e.what());
    return 1;
  }
}
