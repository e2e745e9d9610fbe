// hoidini: the offline command line. Subcommands arrive with their issues (generate, train, eval);
// for now it inspects model files, makes the scripted demo animation and imports GRAB.
//
//   hoidini info --model FILE      describe a model file as JSON
//   hoidini demo-animation ...     reach, grasp, lift and put back a library object (GLB + JSON)
//   hoidini grab-import ...        flattened GRAB sequences + a user's SMPL-X model -> a dataset
#include <charconv>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "data/grab_import.h"
#include "demo_animation.h"
#include "model_summary.h"

namespace {

constexpr const char* kUsage =
    "usage: hoidini <command> [options]\n"
    "commands:\n"
    "  info --model FILE   describe a CPHOI model file (config, parameter counts, provenance) as JSON\n"
    "  demo-animation --object NAME --out FILE.glb [--json FILE.json] [--frames N] [--hand left|right]\n"
    "                      the built-in body reaches for a library object on the table, grasps it, lifts\n"
    "                      it 21 cm, puts it back and returns to rest; prints the motion's metrics as JSON\n"
    "  grab-import --grab DIR --smplx MODEL --out DATASET [--meshes DIR] [--prompts CSV]\n"
    "              [--subjects s1,s2,...] [--test-subjects s10] [--val-subjects s9] [--skip-intents lift]\n"
    "                      GRAB sequences flattened by scripts/grab_flatten.py (DIR/<subject>/<name>.npz)\n"
    "                      with a user's SMPL-X model (a file or folder, docs/grab.md) as a dataset at\n"
    "                      20 fps; meshes default to DIR/contact_meshes; lists may be empty ('')\n";

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) out.push_back(item);
  return out;
}

int grab_import(int argc, char** argv) {
  hoidini::data::GrabImportOptions o;
  std::string smplx;
  for (int i = 0; i < argc; ++i) {
    const std::string opt = argv[i];
    if (i + 1 >= argc) {
      std::fprintf(stderr, "hoidini grab-import: option '%s' needs a value\n", argv[i]);
      return 2;
    }
    const std::string value = argv[++i];
    if (opt == "--grab") {
      o.grab_dir = value;
    } else if (opt == "--smplx") {
      smplx = value;
    } else if (opt == "--out") {
      o.out_dir = value;
    } else if (opt == "--meshes") {
      o.mesh_dir = value;
    } else if (opt == "--prompts") {
      o.prompts_csv = value;
    } else if (opt == "--subjects") {
      o.subjects = split_list(value);
    } else if (opt == "--test-subjects") {
      o.test_subjects = split_list(value);
    } else if (opt == "--val-subjects") {
      o.val_subjects = split_list(value);
    } else if (opt == "--skip-intents") {
      o.skip_intents = split_list(value);
    } else {
      std::fprintf(stderr, "hoidini grab-import: unknown option '%s'\n", argv[i - 1]);
      return 2;
    }
  }
  if (o.grab_dir.empty() || smplx.empty() || o.out_dir.empty()) {
    std::fprintf(stderr, "hoidini grab-import: --grab DIR, --smplx MODEL and --out DATASET are required\n");
    return 2;
  }
  if (o.mesh_dir.empty()) o.mesh_dir = o.grab_dir + "/contact_meshes";
  o.smplx = hoidini::data::grab_smplx_paths(smplx);
  o.on_sequence = [](const hoidini::data::Sequence& s, const hoidini::data::GrabSequenceInfo& info,
                     const std::string& split) {
    std::fprintf(stderr, "%s: %lld frames (of %lld at %lld x) [%s]\n", s.id.c_str(),
                 static_cast<long long>(s.frames()), static_cast<long long>(info.source_frames),
                 static_cast<long long>(info.stride), split.c_str());
  };
  const hoidini::data::GrabImportReport r = hoidini::data::import_grab(o);
  std::printf("imported %lld sequences (%lld frames) into %s; %lld skipped\n",
              static_cast<long long>(r.imported), static_cast<long long>(r.frames), o.out_dir.c_str(),
              static_cast<long long>(r.skipped));
  return 0;
}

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

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    std::fprintf(argc < 2 ? stderr : stdout, "%s", kUsage);
    return argc < 2 ? 2 : 0;
  }
  try {
    if (std::strcmp(argv[1], "info") == 0) return info(argc - 2, argv + 2);
    if (std::strcmp(argv[1], "demo-animation") == 0) return demo_animation(argc - 2, argv + 2);
    if (std::strcmp(argv[1], "grab-import") == 0) return grab_import(argc - 2, argv + 2);
    std::fprintf(stderr, "hoidini: unknown command '%s'\n%s", argv[1], kUsage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hoidini: %s\n", e.what());
    return 1;
  }
}
