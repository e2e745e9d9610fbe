// `hoidini generate`: the command line's flags onto an api::GenerationRequest, one run of the
// generator with a progress bar (Ctrl-C cancels), and the result written as a folder
// (api/output_folder.h). docs/generate.md.
#include <cstdio>
#include <fstream>
#include <memory>

#include "args.h"
#include "commands.h"
#include "data_paths.h"
#include "generator.h"
#include "interrupt.h"
#include "json_fields.h"
#include "nn/check.h"
#include "object_library.h"
#include "output_folder.h"
#include "progress_bar.h"
#include "request_flags.h"

namespace hoidini::cli {

namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

// What the flags say, before any file is read.
struct GenerateFlags {
  api::GenerationRequest request;
  std::string object, units = "auto", scene, out;
  api::DataOverrides data;
  uint64_t seed = 0;
  std::vector<std::string> goals;
};

Args generate_args(GenerateFlags& f) {
  api::GenerationRequest& r = f.request;
  Args a("usage: hoidini generate --prompt TEXT --object PATH|NAME --out DIR [options]");
  a.option("--prompt", r.prompt, "TEXT", "what the person does with the object")
      .option("--object", f.object, "PATH|NAME", "a mesh file (obj, ply, stl, off, gltf, glb) or a library object's name")
      .option("--units", f.units, "U",
              "the mesh file's units: auto (default: metres unless its size says\nmillimetres or centimetres), metres, "
              "centimetres, millimetres")
      .option("--out", f.out, "DIR", "created when missing; gets sample_<k>.json, sample_<k>.glb and run.json")
      .option("--model", f.data.model, "PATH",
              "model file (default $HOIDINI_MODEL, else the data folder's\nmodels/embedded.safetensors)")
      .option("--data-dir", f.data.data_dir, "DIR",
              "the data folder: model, body, objects (default $HOIDINI_DATA_DIR, else\n<install prefix>/share/hoidini)")
      .option("--scene", f.scene, "FILE.json", "table, object pose and start pose (docs/file-formats.md)")
      .option("--frames", r.frames, "N", "output frames at 20 fps, the 15-frame start included (default 115)")
      .option("--samples", r.samples, "K", "samples, generated as one batch (default 1, at most 16)")
      .option("--seed", f.seed, "S", "seed of the noise and the object's point clouds (default 0)")
      .option("--table-height", r.table_height, "H", "the table top's height in metres (default 0.75, or the scene's)")
      .option("--guidance", r.guidance, "S", "classifier-free guidance scale (default 3)")
      .custom(
          "--goal",
          [&f](const std::string& v) {
            api::GoalRequest g;
            const std::string why = parse_goal(v, g);
            if (!why.empty()) return "'" + v + "' " + why;
            f.request.goals.push_back(g);
            f.goals.push_back(v);
            return std::string();
          },
          "FRAME:X,Y,Z[:QX,QY,QZ,QW]",
          "an object goal pose (mesh frame) at a generated output frame (repeatable),\noptimised in phase 1 (docs/dno.md)")
      .custom(
          "--mode",
          [&r](const std::string& v) {
            const std::optional<dno::Mode> m = dno::find_mode(v);
            if (m) r.mode = *m;
            return m ? std::string() : api::mode_choice(v);
          },
          "M",
          "hoidini (default), inference_only, phase2_only, single_phase, nn_contacts,\nclassifier_guidance (docs/dno.md)");
  add_dno_options(a, r.dno);
  a.option("--threads", r.threads, "N", "OpenMP threads of the job (default $OMP_NUM_THREADS, else every core)")
      .flag("--keep-phases", r.keep_phases, "also write sample_<k>_phase0 and sample_<k>_phase1 (.json, .glb)");
  return a;
}

// The scene file's values; Error (one line) naming the file for a file that is not JSON, and the
// violations in the file's own keys.
api::SceneRequest read_scene_file(const std::string& path, std::vector<api::FieldViolation>& violations) {
  std::ifstream in(path);
  HOI_CHECK(in, path, ": cannot read the scene file");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::exception& e) {
    HOI_FAIL(path, ": not valid JSON (", e.what(), ")");
  }
  api::FieldReader reader(violations, api::KeyStyle::Snake);
  return api::parse_scene(j, reader, "scene");
}

// Loads, runs and writes; returns the exit status.
int run(GenerateFlags& f) {
  const Clock::time_point t0 = Clock::now();
  api::GenerationRequest& r = f.request;
  const FlagNames names{f.goals, f.scene};
  std::vector<api::FieldViolation> violations;
  try {
    api::check_output_folder(f.out);
    if (!f.scene.empty()) r.scene = read_scene_file(f.scene, violations);
    if (violations.empty()) r.scene.validate("scene", api::KeyStyle::Snake, violations);  // in the file's own keys
    if (!violations.empty()) return failure("generate", flag_messages(violations, names));
    if (api::looks_like_mesh_path(f.object)) {
      geometry::MeshLoadOptions options;
      options.units = *api::parse_units(f.units);
      r.object.mesh = api::load_mesh_object(f.object, options);
    } else {
      r.object.library = f.object;
    }
  } catch (const Error& e) {
    return failure("generate", e.what());
  }
  std::unique_ptr<api::Generator> generator;
  try {
    generator = api::Generator::load(api::resolve_data_paths(f.data));
  } catch (const std::exception& e) {
    return failure("generate", e.what());
  }
  const double load_s = std::chrono::duration<double>(Clock::now() - t0).count();
  api::CancelToken cancel;
  api::JobHooks hooks;
  hooks.cancel = &cancel;
  hooks.progress = [bar = std::make_shared<JobProgressBar>("generate")](const api::JobProgress& p) { (*bar)(p); };
  api::GenerationResult result;
  const InterruptScope interrupt(cancel);
  try {
    result = generator->run(r, hooks);
  } catch (const api::JobError& e) {
    if (e.kind() == api::ErrorKind::InvalidArgument) return failure("generate", flag_messages(e.violations(), names));
    if (e.kind() == api::ErrorKind::Cancelled) return failure("generate", "cancelled; nothing was written", 130);
    return failure("generate", e.what());
  }
  if (cancel.cancelled()) return failure("generate", "cancelled; nothing was written", 130);  // during the export
  for (const std::string& w : result.warnings) std::fprintf(stderr, "hoidini generate: warning: %s\n", w.c_str());
  json timings = result.timings;
  timings["load_s"] = load_s;
  timings["total_s"] = std::chrono::duration<double>(Clock::now() - t0).count();
  try {
    const std::vector<std::string> files = api::write_output_folder(f.out, result, timings);
    std::printf("%s\n", json{{"files", files}, {"timings", timings}}.dump(2, ' ', false, json::error_handler_t::replace).c_str());
  } catch (const Error& e) {
    return failure("generate", e.what());
  }
  return 0;
}

}  // namespace

int generate_command(const Words& words) {
  GenerateFlags f;
  Args args = generate_args(f);
  const auto check = [&] {
    if (!api::parse_units(f.units))
      throw UsageError("--units must be auto, metres, centimetres or millimetres, got '" + f.units + "'");
    if (f.request.prompt.empty() || f.object.empty() || f.out.empty())
      throw UsageError("--prompt TEXT, --object PATH|NAME and --out DIR are required (see hoidini generate --help)");
  };
  if (const std::optional<int> code = parse_command(
          args, words, "generate", check, "The same binary, thread count, seed and inputs give byte-identical sample files.\n"))
    return *code;
  f.request.seed = f.seed;
  return run(f);
}

}  // namespace hoidini::cli
