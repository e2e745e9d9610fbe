// hoidini: the offline command line; each subcommand parses its options and calls api/ (eval arrives
// with its issue).
//
//   hoidini info --model FILE      describe a model file as JSON
//   hoidini demo-animation ...     reach, grasp, lift and put back a library object (GLB + JSON)
//   hoidini generate ...           sample the CPHOI model: prompt + object -> animations (GLB + JSON)
//   hoidini train ...              train a model on an interaction dataset (api/train_command.h)
//   hoidini grab-import ...        flattened GRAB sequences + a user's SMPL-X model -> a dataset
//   hoidini synthesize ...         the synthetic HOI dataset (docs/synthetic_data.md)
#include <charconv>
#include <chrono>
#include <functional>
#include <memory>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "data/grab_import.h"
#include "demo_animation.h"
#include "generate.h"
#include "model_summary.h"
#include "progress_bar.h"
#include "eval_command.h"
#include "synthesize.h"
#include "train_command.h"

namespace {

constexpr const char* kUsage =
    "usage: hoidini <command> [options]\n"
    "commands:\n"
    "  info --model FILE   describe a CPHOI model file (config, parameter counts, provenance) as JSON\n"
    "  demo-animation --object NAME --out FILE.glb [--json FILE.json] [--frames N] [--hand left|right]\n"
    "                      the built-in body reaches for a library object on the table, grasps it, lifts\n"
    "                      it 21 cm, puts it back and returns to rest; prints the motion's metrics as JSON\n"
    "  generate --prompt TEXT --object PATH|NAME --out DIR [options]\n"
    "                      sample the CPHOI model (DDIM, classifier-free guidance, autoregressive) and\n"
    "                      write DIR/sample_<k>.json and .glb; 'hoidini generate --help' lists the options\n"
    "  eval --data DIR --out DIR [options]\n"
    "                      the generation modes on a dataset's held-out sequences against the data's own\n"
    "                      figures (the paper's Table 1); 'hoidini eval --help' lists the options\n"
    "  train --data DIR --out DIR [--preset tiny|embedded] [--steps N] [--batch B] [--seed S] [--lr X]\n"
    "        [--val-every N] [--checkpoint-every N] [--no-plot] [--resume]\n"
    "                      train a model on a dataset (docs/training.md); DIR gets checkpoint, log.csv,\n"
    "                      curves.png and model.safetensors; Ctrl-C stops with a checkpoint, --resume\n"
    "                      continues it\n"
    "  train --init MODEL --data DIR --out DIR --steps N [--batch B] [--seed S] [--lr X] [...]\n"
    "                      continue a released model file (a fine-tune: its config, normaliser and\n"
    "                      weights, a fresh optimiser, its training options unless given)\n"
    "  train --score MODEL --data DIR [--seed S] [--batch B]\n"
    "                      a model file's x0 loss on DIR's val split next to the repeat-last baseline,\n"
    "                      as JSON on stdout (how models/README.md checks the embedded model)\n"
    "  grab-import --grab DIR --smplx MODEL --out DATASET [--meshes DIR] [--prompts CSV]\n"
    "              [--subjects s1,s2,...] [--test-subjects s10] [--val-subjects s9] [--skip-intents lift]\n"
    "                      GRAB sequences flattened by scripts/grab_flatten.py (DIR/<subject>/<name>.npz)\n"
    "                      with a user's SMPL-X model (a file or folder, docs/grab.md) as a dataset at\n"
    "                      20 fps; meshes default to DIR/contact_meshes; lists may be empty ('')\n"
    "  synthesize --out DIR [--per-pair N] [--seed S] [--objects A,B] [--actions A,B] [--val F] [--test F]\n"
    "             [--min-frames N] [--glb]\n"
    "                      the synthetic training set (docs/synthetic_data.md): N sequences per fitting\n"
    "                      action x object pair; prints its summary and quality gates as JSON, exit 3\n"
    "                      when a gate fails\n";

// The DNO options generate and eval share (api::DnoRequest).
#define DNO_OPTIONS_HELP                                                                                  \
  "  --dno-steps P1,P2      DNO steps of phase 1 and phase 2 (default 200,200 for the embedded model,\n"  \
  "                         350,350 for the paper's)\n"                                                   \
  "  --dno-lr L1,L2         DNO's peak learning rates of phase 1 and phase 2 (default 0.3,0.3 for the\n"  \
  "                         embedded model, 0.9,0.9 for the paper's)\n"                                   \
  "  --cg-scale S           classifier_guidance: step length of x0_hat per sampling step (default 2)\n"   \
  "  --contact-refit N      phase 2 refits the contact points to the hand's shape every N steps, 0 for\n" \
  "                         never (default 50 for the embedded model, 0 for the paper's; docs/dno.md)\n"  \
  "  --grasp-refine N       phase 3 (hoidini, phase2_only): N steps of the grasp refinement of the\n"     \
  "                         arms and fingers, 0 for none (default 300 for the embedded model, 0 for\n"    \
  "                         the paper's; docs/dno.md)\n"

constexpr const char* kGenerateUsage =
    "usage: hoidini generate --prompt TEXT --object PATH|NAME --out DIR [options]\n"
    "  --prompt TEXT          what the person does with the object\n"
    "  --object PATH|NAME     a mesh file (obj, ply, stl, off, gltf, glb) or a library object's name\n"
    "  --out DIR              created when missing; gets sample_<k>.json, sample_<k>.glb and run.json\n"
    "  --model PATH           model file (default $HOIDINI_MODEL, else models/embedded.safetensors)\n"
    "  --scene FILE.json      table, object pose and start pose (docs/file-formats.md)\n"
    "  --frames N             output frames at 20 fps, the 15-frame start included (default 115)\n"
    "  --samples K            samples, generated as one batch (default 1, at most 16)\n"
    "  --seed S               seed of the noise and the object's point clouds (default 0)\n"
    "  --table-height H       the table top's height in metres (default 0.75, or the scene's)\n"
    "  --guidance S           classifier-free guidance scale (default 3)\n"
    "  --goal FRAME:X,Y,Z[:QX,QY,QZ,QW]\n"
    "                         an object goal pose (mesh frame) at a generated output frame (repeatable),\n"
    "                         optimised in phase 1 (docs/dno.md)\n"
    "  --mode M               hoidini (default), inference_only, phase2_only, single_phase, nn_contacts,\n"
    "                         classifier_guidance (docs/dno.md)\n" DNO_OPTIONS_HELP
    "  --keep-phases          also write sample_<k>_phase0 and sample_<k>_phase1 (.json, .glb)\n"
    "The same binary, thread count, seed and inputs give byte-identical sample files.\n";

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

// A progress bar (api/progress_bar.h) fed by a (done, total, note) callback; the rate is the mean
// time per item so far, the note (generate: phase, segment, step, loss) follows the figures.
std::function<void(int64_t, int64_t, const std::string&)> noted_progress(const char* label, const char* unit) {
  auto bar = std::make_shared<std::unique_ptr<hoidini::api::ProgressBar>>();
  const auto start = std::chrono::steady_clock::now();
  return [=](int64_t done, int64_t total, const std::string& note) {
    if (!*bar) *bar = std::make_unique<hoidini::api::ProgressBar>(label, total, unit);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    (*bar)->update(done, done > 0 ? seconds / double(done) : 0, note);
    if (done == total) (*bar)->finish();
  };
}

std::function<void(int64_t, int64_t)> bar_progress(const char* label, const char* unit) {
  return [f = noted_progress(label, unit)](int64_t done, int64_t total) { f(done, total, ""); };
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

bool parse_int(const std::string& v, int64_t& out) {
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), out);
  return ec == std::errc() && end == v.data() + v.size() && !v.empty();
}

bool parse_double(const std::string& v, double& out) {
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), out);
  return ec == std::errc() && end == v.data() + v.size() && !v.empty();
}

// The error's text on one line (some errors list several problems).
std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  return s;
}

// "A,B" -> out; false unless exactly two numbers of the type.
template <class T>
bool parse_pair(const std::string& v, std::optional<std::array<T, 2>>& out) {
  const std::vector<std::string> parts = split_list(v);
  std::array<T, 2> p{};
  bool ok = parts.size() == 2 && v.find(",,") == std::string::npos;
  for (size_t i = 0; ok && i < 2; ++i) {
    if constexpr (std::is_integral_v<T>) {
      ok = parse_int(parts[i], p[i]);
    } else {
      ok = parse_double(parts[i], p[i]);
    }
  }
  if (ok) out = p;
  return ok;
}

bool is_dno_option(const std::string& opt) {
  return opt == "--dno-steps" || opt == "--dno-lr" || opt == "--cg-scale" || opt == "--contact-refit" ||
         opt == "--grasp-refine";
}

// Parses one of the DNO options into r; returns why the value is bad, or "".
std::string parse_dno_option(const std::string& opt, const std::string& v, hoidini::api::DnoRequest& r) {
  const std::string got = ", got '" + v + "'";
  if (opt == "--dno-steps")
    return parse_pair(v, r.steps) ? "" : "--dno-steps must be two integers P1,P2" + got;
  if (opt == "--dno-lr") return parse_pair(v, r.lr) ? "" : "--dno-lr must be two numbers L1,L2" + got;
  if (opt == "--cg-scale") return parse_double(v, r.cg_scale) ? "" : "--cg-scale must be a number" + got;
  // The two counts left of is_dno_option's list.
  std::optional<int64_t>& count = opt == "--contact-refit" ? r.contact_refit : r.grasp_refine;
  int64_t n = 0;
  if (!parse_int(v, n)) return opt + " must be an integer" + got;
  count = n;
  return "";
}

constexpr const char* kEvalUsage =
    "usage: hoidini eval --data DIR[,DIR...] --out DIR [options]\n"
    "  --data DIR[,DIR...]    datasets (hoidini synthesize); their held-out sequences are the jobs, and\n"
    "                         those of the library's held-out objects also get a table of their own\n"
    "  --out DIR              gets eval.json (every output's metrics) and eval.md (the table)\n"
    "  --split NAME           test (default) or val\n"
    "  --sequences N          at most N sequences, round-robin over objects (default 16)\n"
    "  --seeds K              samples per sequence, seeds 0..K-1 (default 2; diversity needs 2)\n"
    "  --frames N             output frames, the 15-frame start included (default 115)\n"
    "  --modes M1,M2,...      the modes (default all six: docs/dno.md)\n" DNO_OPTIONS_HELP
    "  --model PATH           model file (default $HOIDINI_MODEL, else models/embedded.safetensors)\n";

int eval_command(int argc, char** argv) {
  hoidini::api::EvalRequest req;
  auto bad = [](const std::string& why) {
    std::fprintf(stderr, "hoidini eval: %s\n", why.c_str());
    return 2;
  };
  for (int i = 0; i < argc; ++i) {
    const std::string opt = argv[i];
    if (opt == "--help" || opt == "-h") {
      std::printf("%s", kEvalUsage);
      return 0;
    }
    static const char* const kOptions[] = {"--data",  "--out",    "--split", "--sequences",
                                           "--seeds", "--frames", "--modes", "--model"};
    bool known = is_dno_option(opt);
    for (const char* o : kOptions) known = known || opt == o;
    if (!known) return bad("unknown option '" + opt + "' (see hoidini eval --help)");
    if (i + 1 >= argc) return bad(opt + " needs a value");
    const std::string v = argv[++i];
    int64_t n = 0;
    if (opt == "--data") {
      req.data_dir = v;
    } else if (opt == "--out") {
      req.out_dir = v;
    } else if (opt == "--split") {
      req.split = v;
    } else if (opt == "--model") {
      req.model = v;
    } else if (opt == "--modes") {
      req.modes = split_list(v);
    } else if (is_dno_option(opt)) {
      if (const std::string why = parse_dno_option(opt, v, req.dno); !why.empty()) return bad(why);
    } else {
      if (!parse_int(v, n)) return bad(opt + " must be an integer, got '" + v + "'");
      (opt == "--sequences" ? req.limit : opt == "--seeds" ? req.seeds : req.frames) = n;
    }
  }
  if (req.data_dir.empty() || req.out_dir.empty()) return bad("--data DIR and --out DIR are required");
  req.progress = noted_progress("eval", "output");
  try {
    const hoidini::api::EvalResult r = hoidini::api::run_eval(req);
    std::printf("%s", r.table.c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hoidini eval: %s\n", one_line(e.what()).c_str());
    return 1;
  }
}

int generate(int argc, char** argv) {
  hoidini::api::GenerateRequest req;
  auto bad = [](const std::string& why) {
    std::fprintf(stderr, "hoidini generate: %s\n", why.c_str());
    return 2;
  };
  for (int i = 0; i < argc; ++i) {
    const std::string opt = argv[i];
    if (opt == "--help" || opt == "-h") {
      std::printf("%s", kGenerateUsage);
      return 0;
    }
    if (opt == "--keep-phases") {
      req.keep_phases = true;
      continue;
    }
    static const char* const kOptions[] = {"--prompt",       "--object",  "--model",    "--scene",
                                           "--frames",       "--samples", "--seed",     "--out",
                                           "--table-height", "--goal",    "--guidance", "--mode"};
    bool known = is_dno_option(opt);
    for (const char* o : kOptions) known = known || opt == o;
    if (!known) return bad("unknown option '" + opt + "' (see hoidini generate --help)");
    if (i + 1 >= argc) return bad(opt + " needs a value");
    const std::string v = argv[++i];
    int64_t n = 0;
    double x = 0;
    if (opt == "--prompt") {
      req.prompt = v;
    } else if (opt == "--object") {
      req.object = v;
    } else if (opt == "--model") {
      req.model = v;
    } else if (opt == "--scene") {
      req.scene = v;
    } else if (opt == "--out") {
      req.out_dir = v;
    } else if (opt == "--frames") {
      if (!parse_int(v, n)) return bad("--frames must be an integer, got '" + v + "'");
      req.frames = n;
    } else if (opt == "--samples") {
      if (!parse_int(v, n)) return bad("--samples must be an integer, got '" + v + "'");
      req.samples = n;
    } else if (opt == "--seed") {
      uint64_t seed = 0;
      const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), seed);
      if (ec != std::errc() || end != v.data() + v.size() || v.empty())
        return bad("--seed must be a non-negative integer, got '" + v + "'");
      req.seed = seed;
    } else if (opt == "--table-height") {
      if (!parse_double(v, x)) return bad("--table-height must be a number, got '" + v + "'");
      req.table_height = x;
    } else if (opt == "--guidance") {
      if (!parse_double(v, x)) return bad("--guidance must be a number, got '" + v + "'");
      req.guidance = x;
    } else if (opt == "--mode") {
      req.mode = v;
    } else if (is_dno_option(opt)) {
      if (const std::string why = parse_dno_option(opt, v, req.dno); !why.empty()) return bad(why);
    } else {
      try {
        req.goals.push_back(hoidini::api::parse_goal(v));
      } catch (const std::exception& e) {
        return bad(e.what());
      }
    }
  }
  if (req.prompt.empty() || req.object.empty() || req.out_dir.empty())
    return bad("--prompt TEXT, --object PATH|NAME and --out DIR are required (see hoidini generate --help)");
  req.progress = noted_progress("generate", "step");  // after every denoiser, DNO or guidance step
  try {
    const hoidini::api::GenerateResult r = hoidini::api::run_generate(req);
    std::printf("%s\n", nlohmann::json{{"files", r.files}, {"timings", r.timings}}.dump(2).c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hoidini generate: %s\n", one_line(e.what()).c_str());
    return 1;
  }
}

int train(int argc, char** argv) {
  hoidini::api::TrainRequest req;
  try {
    req = hoidini::api::parse_train_args(std::vector<std::string>(argv, argv + argc));
  } catch (const hoidini::Error& e) {
    std::fprintf(stderr, "hoidini train: %s\n", e.what());
    return 2;
  }
  if (!req.score.empty()) {
    try {
      hoidini::api::run_score(req);
      return 0;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "hoidini train: %s\n", one_line(e.what()).c_str());
      return 1;
    }
  }
  return hoidini::api::run_train(req) ? 0 : 130;  // 130: stopped by Ctrl-C, as a shell reports it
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
  req.progress = bar_progress("synthesize", "sequence");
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
    if (std::strcmp(argv[1], "generate") == 0) return generate(argc - 2, argv + 2);
    if (std::strcmp(argv[1], "eval") == 0) return eval_command(argc - 2, argv + 2);
    if (std::strcmp(argv[1], "train") == 0) return train(argc - 2, argv + 2);
    if (std::strcmp(argv[1], "grab-import") == 0) return grab_import(argc - 2, argv + 2);
    if (std::strcmp(argv[1], "synthesize") == 0) return synthesize(argc - 2, argv + 2);
    std::fprintf(stderr, "hoidini: unknown command '%s'\n%s", argv[1], kUsage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hoidini: %s\n", e.what());
    return 1;
  }
}
