// hoidini: the offline command line. Subcommands arrive with their issues (generate, train, eval);
// for now it inspects model files, makes the scripted demo animation and the synthetic training set.
//
//   hoidini info --model FILE      describe a model file as JSON
//   hoidini demo-animation ...     reach, grasp, lift and put back a library object (GLB + JSON)
//   hoidini synthesize ...         the synthetic HOI dataset (docs/synthetic_data.md)
#include <charconv>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "demo_animation.h"
#include "model_summary.h"
#include "synthesize.h"

namespace {

constexpr const char* kUsage =
    "usage: hoidini <command> [options]\n"
    "commands:\n"
    "  info --model FILE   describe a CPHOI model file (config, parameter counts, provenance) as JSON\n"
    "  demo-animation --object NAME --out FILE.glb [--json FILE.json] [--frames N] [--hand left|right]\n"
    "                      the built-in body reaches for a library object on the table, grasps it, lifts\n"
    "                      it 21 cm, puts it back and returns to rest; prints the motion's metrics as JSON\n"
    "  synthesize --out DIR [--per-pair N] [--seed S] [--objects A,B] [--actions A,B] [--val F] [--test F]\n"
    "             [--min-frames N] [--glb]\n"
    "                      the synthetic training set (docs/synthetic_data.md): N sequences per fitting\n"
    "                      action x object pair; prints its summary and quality gates as JSON, exit 3\n"
    "                      when a gate fails\n";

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

std::vector<std::string> split_list(const std::string& v) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= v.size()) {
    const size_t comma = v.find(',', start);
    const std::string item = v.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    if (!item.empty()) out.push_back(item);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return out;
}

template <class T>
bool parse_number(const std::string& v, T& out) {
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), out);
  return ec == std::errc() && end == v.data() + v.size();
}

int synthesize(int argc, char** argv) {
  hoidini::api::SynthesizeRequest req;
  for (int i = 0; i < argc; ++i) {
    const std::string opt = argv[i];
    if (opt == "--glb") {
      req.glb = true;
      continue;
    }
    const bool known = opt == "--out" || opt == "--per-pair" || opt == "--seed" || opt == "--objects" ||
                       opt == "--actions" || opt == "--val" || opt == "--test" || opt == "--min-frames";
    if (!known || i + 1 >= argc) {
      std::fprintf(stderr, "hoidini synthesize: unknown or incomplete option '%s'\n", argv[i]);
      return 2;
    }
    const std::string value = argv[++i];
    bool ok = true;
    if (opt == "--out") req.out_dir = value;
    else if (opt == "--per-pair") ok = parse_number(value, req.per_pair);
    else if (opt == "--seed") ok = parse_number(value, req.seed);
    else if (opt == "--objects") req.objects = split_list(value);
    else if (opt == "--actions") req.actions = split_list(value);
    else if (opt == "--val") ok = parse_number(value, req.val_fraction);
    else if (opt == "--test") ok = parse_number(value, req.test_fraction);
    else ok = parse_number(value, req.min_frames);
    if (!ok) {
      std::fprintf(stderr, "hoidini synthesize: %s must be a number, got '%s'\n", opt.c_str(), value.c_str());
      return 2;
    }
  }
  if (req.out_dir.empty()) {
    std::fprintf(stderr, "hoidini synthesize: --out DIR is required\n");
    return 2;
  }
  req.progress = [](int64_t done, int64_t total) {
    std::fprintf(stderr, "\rsynthesize: %lld / %lld sequences", static_cast<long long>(done),
                 static_cast<long long>(total));
    if (done == total) std::fprintf(stderr, "\n");
  };
  const hoidini::api::SynthesizeResult r = hoidini::api::run_synthesize(req);
  std::printf("%s\n", r.summary.dump(2).c_str());
  if (!r.gates_passed) {
    std::fprintf(stderr, "hoidini synthesize: a quality gate failed (see \"gates\")\n");
    return 3;
  }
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
    if (std::strcmp(argv[1], "demo-animation") == 0) return demo_animation(argc - 2, argv + 2);
    if (std::strcmp(argv[1], "synthesize") == 0) return synthesize(argc - 2, argv + 2);
    std::fprintf(stderr, "hoidini: unknown command '%s'\n%s", argv[1], kUsage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hoidini: %s\n", e.what());
    return 1;
  }
}
