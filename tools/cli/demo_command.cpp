// `hoidini demo-animation`: the scripted reach, grasp, lift and put back of a library object
// without a model (api/demo_animation.h, docs/demo.md); prints the motion's metrics as JSON.
#include <cstdio>

#include "args.h"
#include "body/builtin_body.h"
#include "commands.h"
#include "data_paths.h"
#include "demo_animation.h"

namespace hoidini::cli {

int demo_animation_command(const Words& words) {
  api::DemoRequest req;
  std::string hand = "right";
  api::DataOverrides paths;
  Args args("usage: hoidini demo-animation --object NAME --out FILE.glb [options]");
  args.option("--object", req.object, "NAME", "a library object's name")
      .option("--out", req.glb_path, "FILE.glb", "the GLB to write")
      .option("--json", req.json_path, "FILE.json", "also the animation JSON (docs/animation-json.md)")
      .option("--frames", req.options.frames, "N", "frames at 20 fps")
      .option("--hand", hand, "left|right", "the hand that grasps (default right)")
      .option("--data-dir", paths.data_dir, "DIR", "the data folder: body, objects (default: the install's)");
  const auto check = [&] {
    const int64_t lo = data::kDemoMinFrames, hi = data::kDemoMaxFrames;
    if (req.options.frames < lo || req.options.frames > hi)
      throw UsageError("--frames must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " +
                       std::to_string(req.options.frames));
    if (hand != "left" && hand != "right") throw UsageError("--hand must be left or right, got '" + hand + "'");
    if (req.object.empty() || req.glb_path.empty()) throw UsageError("--object NAME and --out FILE.glb are required");
  };
  if (const std::optional<int> code = parse_command(args, words, "demo-animation", check)) return *code;
  req.options.side = hand == "left" ? body::Side::Left : body::Side::Right;
  try {
    const api::DataPaths p = api::resolve_data_paths(paths);
    const nlohmann::json metrics =
        api::run_demo_animation(req, body::load_builtin_body(p.body), api::ObjectLibrary::open(p.objects));
    std::printf("%s\n", metrics.dump(2).c_str());
    return 0;
  } catch (const std::exception& e) {
    return failure("demo-animation", e.what());
  }
}

}  // namespace hoidini::cli
