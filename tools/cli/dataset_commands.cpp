// The commands that make datasets: `hoidini synthesize` (the synthetic training set, synthesize.h,
// docs/synthetic_data.md) and `hoidini grab-import` (GRAB sequences with a user's SMPL-X model,
// data/grab_import.h, docs/grab.md).
#include <cstdio>

#include "args.h"
#include "body/builtin_body.h"
#include "commands.h"
#include "data/grab_import.h"
#include "data_paths.h"
#include "progress_bar.h"
#include "synthesize.h"

namespace hoidini::cli {

int synthesize_command(const Words& words) {
  SynthesizeRequest req;
  api::DataOverrides paths;
  Args args("usage: hoidini synthesize --out DIR [options]");
  args.option("--out", req.out_dir, "DIR", "the dataset folder (must not exist, or be empty)")
      .option("--per-pair", req.per_pair, "N", "sequences per fitting action x object pair (default 4)")
      .option("--seed", req.seed, "S", "seed of the set (default 0)")
      .option("--objects", req.objects, "A,B", "library objects (default: every one not held out)")
      .option("--actions", req.actions, "A,B", "actions (default all eight)")
      .option("--val", req.val_fraction, "F", "fraction of sequences in the val split (default 0.08)")
      .option("--test", req.test_fraction, "F", "fraction in the test split (default 0.04)")
      .option("--min-frames", req.min_frames, "N", "frames every sequence has at least (default 115)")
      .option(
          "--knees", req.knees, "S",
          "knees bent as the body leans, a share of the full crouch in [0, 1.5] (default 1; 0: straight legs)")
      .flag("--glb", req.glb, "also a GLB preview per sequence")
      .option("--data-dir", paths.data_dir, "DIR", "the data folder: body, objects (default: the install's)");
  const auto check = [&] {
    if (req.out_dir.empty()) throw UsageError("--out DIR is required");
  };
  if (const std::optional<int> code = parse_command(args, words, "synthesize", check)) return *code;
  auto bar = std::make_shared<std::unique_ptr<ProgressBar>>();
  const auto start = std::chrono::steady_clock::now();
  req.progress = [bar, start](int64_t done, int64_t total) {
    if (!*bar) *bar = std::make_unique<ProgressBar>("synthesize", total, "sequence");
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    (*bar)->update(done, done > 0 ? s / double(done) : 0);
    if (done == total) (*bar)->finish();
  };
  try {
    const api::DataPaths p = api::resolve_data_paths(paths);
    const SynthesizeResult r =
        run_synthesize(req, body::load_builtin_body(p.body), api::ObjectLibrary::open(p.objects));
    std::printf("%s\n", r.summary.dump(2).c_str());
    if (!r.gates_passed) return failure("synthesize", "a quality gate failed (see \"gates\")", 3);
    return 0;
  } catch (const std::exception& e) {
    return failure("synthesize", e.what(), 1);
  }
}

int grab_import_command(const Words& words) {
  data::GrabImportOptions o;
  std::string smplx;
  Args args("usage: hoidini grab-import --grab DIR --smplx MODEL --out DATASET [options]");
  args.option("--grab", o.grab_dir, "DIR", "GRAB flattened by scripts/grab_flatten.py (DIR/<subject>/<name>.npz)")
      .option("--smplx", smplx, "MODEL", "the user's SMPL-X model, a file or folder (docs/grab.md)")
      .option("--out", o.out_dir, "DATASET", "the dataset folder to write (20 fps)")
      .option("--meshes", o.mesh_dir, "DIR", "the object meshes (default DIR/contact_meshes)")
      .option("--prompts", o.prompts_csv, "CSV", "prompts per sequence")
      .option("--subjects", o.subjects, "s1,s2,...", "the subjects to import (default all)")
      .option("--test-subjects", o.test_subjects, "s10", "the subjects of the test split")
      .option("--val-subjects", o.val_subjects, "s9", "the subjects of the val split")
      .option("--skip-intents", o.skip_intents, "lift", "intents to leave out; lists may be empty ('')");
  const auto check = [&] {
    if (o.grab_dir.empty() || smplx.empty() || o.out_dir.empty())
      throw UsageError("--grab DIR, --smplx MODEL and --out DATASET are required");
  };
  if (const std::optional<int> code = parse_command(args, words, "grab-import", check)) return *code;
  if (o.mesh_dir.empty()) o.mesh_dir = o.grab_dir + "/contact_meshes";
  try {
    o.smplx = data::grab_smplx_paths(smplx);
    o.on_sequence = [](const data::Sequence& s, const data::GrabSequenceInfo& info, const std::string& split) {
      std::fprintf(stderr, "%s: %lld frames (of %lld at %lld x) [%s]\n", s.id.c_str(), static_cast<long long>(s.frames()),
                   static_cast<long long>(info.source_frames), static_cast<long long>(info.stride), split.c_str());
    };
    const data::GrabImportReport r = data::import_grab(o);
    std::printf("imported %lld sequences (%lld frames) into %s; %lld skipped\n", static_cast<long long>(r.imported),
                static_cast<long long>(r.frames), o.out_dir.c_str(), static_cast<long long>(r.skipped));
    return 0;
  } catch (const std::exception& e) {
    return failure("grab-import", e.what(), 1);
  }
}

}  // namespace hoidini::cli
