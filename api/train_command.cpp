#include "train_command.h"

#include <algorithm>
#include <atomic>
#include <charconv>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "nn/atomic_file.h"
#include "nn/check.h"
#include "object_library.h"
#include "progress_bar.h"
#include "train/presets.h"
#include "train/trainer.h"

namespace hoidini::api {

namespace fs = std::filesystem;

namespace {

template <class T>
T parse_number(const std::string& opt, const std::string& v, T min) {
  T x{};
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
  HOI_CHECK(ec == std::errc() && end == v.data() + v.size() && x >= min, opt, " must be a number >= ", min,
            ", got '", v, "'");
  return x;
}

// Validation and checkpoints of a fine-tune (--init), unless given: the embedded preset's.
constexpr int64_t kFineTuneInterval = 500;

std::atomic<bool> g_stop{false};
extern "C" void on_interrupt(int) {
  g_stop = true;
}

struct RunSettings {
  std::string preset;
  int64_t steps = 0, val_every = 0, checkpoint_every = 0;
};

RunSettings read_run(const std::string& path) {
  std::ifstream in(path);
  HOI_CHECK(in, path, ": cannot read (was this folder made by hoidini train?)");
  try {
    const auto j = nlohmann::json::parse(in);
    return {j.at("preset"), j.at("steps"), j.at("val_every"), j.at("checkpoint_every")};
  } catch (const nlohmann::json::exception& e) {
    HOI_FAIL(path, ": ", e.what());
  }
}

void write_run(const std::string& path, const RunSettings& r) {
  const nlohmann::json j = {{"preset", r.preset},
                            {"steps", r.steps},
                            {"val_every", r.val_every},
                            {"checkpoint_every", r.checkpoint_every}};
  nn::write_file_atomically(path, [&](std::ostream& o) { o << j.dump(2) << '\n'; });
}

// The plot is optional: a machine without matplotlib still trains.
void plot(const std::string& log, const std::string& png) {
  const std::string cmd = "/usr/bin/python3 '" HOIDINI_SCRIPTS_DIR "/plot_training.py' '" + log + "' '" +
                          png + "' > /dev/null 2>&1";
  if (std::system(cmd.c_str()) == 0)
    std::fprintf(stderr, "curves: %s\n", png.c_str());
  else
    std::fprintf(stderr,
                 "curves: not plotted (needs /usr/bin/python3 with matplotlib, scripts/install-deps)\n");
}

}  // namespace

TrainRequest parse_train_args(const std::vector<std::string>& args) {
  TrainRequest r;
  for (size_t i = 0; i < args.size(); ++i) {
    const std::string& opt = args[i];
    if (opt == "--resume") {
      r.resume = true;
      continue;
    }
    if (opt == "--no-plot") {
      r.plot = false;
      continue;
    }
    HOI_CHECK(opt.rfind("--", 0) == 0 && i + 1 < args.size(), "unknown or incomplete option '", opt, "'");
    const std::string& v = args[++i];
    if (opt == "--data") {
      r.data = v;
    } else if (opt == "--out") {
      r.out = v;
    } else if (opt == "--score") {
      r.score = v;
    } else if (opt == "--init") {
      r.init = v;
    } else if (opt == "--preset") {
      train::training_preset(v);  // names the presets when unknown
      r.preset = v;
    } else if (opt == "--steps") {
      r.steps = parse_number<int64_t>(opt, v, 1);
    } else if (opt == "--batch") {
      r.batch = parse_number<int64_t>(opt, v, 1);
    } else if (opt == "--seed") {
      r.seed = parse_number<uint64_t>(opt, v, 0);
    } else if (opt == "--val-every") {
      r.val_every = parse_number<int64_t>(opt, v, 0);
    } else if (opt == "--checkpoint-every") {
      r.checkpoint_every = parse_number<int64_t>(opt, v, 0);
    } else if (opt == "--lr") {
      r.lr = parse_number<double>(opt, v, 0);
      HOI_CHECK(*r.lr > 0, "--lr must be positive");
    } else {
      HOI_FAIL("unknown option '", opt, "'");
    }
  }
  if (!r.score.empty()) {
    HOI_CHECK(!r.data.empty(), "--score MODEL needs --data DIR");
    HOI_CHECK(r.out.empty() && !r.resume && !r.preset && !r.steps && !r.lr && !r.val_every &&
                  !r.checkpoint_every,
              "--score MODEL takes only --data, --seed and --batch");
    return r;
  }
  HOI_CHECK(!r.data.empty() && !r.out.empty(), "--data DIR and --out DIR are required");
  if (!r.init.empty()) {
    HOI_CHECK(!r.resume, "--init MODEL starts a run; continue it later with --resume alone");
    HOI_CHECK(!r.preset, "--init MODEL takes the model's configuration; --preset does not apply");
    HOI_CHECK(r.steps.has_value(), "--init MODEL needs --steps N (the fine-tune's own steps)");
  }
  HOI_CHECK(!r.resume || (!r.preset && !r.batch && !r.seed && !r.lr),
            "--preset, --batch, --seed and --lr are fixed by the checkpoint; --resume takes none of them");
  return r;
}

std::string resolve_object(const std::string& dataset_dir, const std::string& object) {
  const std::vector<std::string> names = library_object_names();
  if (std::find(names.begin(), names.end(), object) != names.end()) return library_object_path(object);
  const fs::path p = fs::path(object).is_absolute() ? fs::path(object) : fs::path(dataset_dir) / object;
  HOI_CHECK(fs::is_regular_file(p), "object '", object, "' is neither a library object nor a mesh file (",
            p.string(), ")");
  return p.string();
}

void run_score(const TrainRequest& req) {
  train::TrainingData data = train::TrainingData::load(
      req.data, [&](const std::string& object) { return resolve_object(req.data, object); });
  const std::string fingerprint = data.fingerprint();
  train::TrainOptions o;  // validation reads only the seed, the batch and the window count
  if (req.seed) o.seed = *req.seed;
  if (req.batch) o.batch = *req.batch;
  const train::ModelScore s = train::Trainer::score_model(req.score, std::move(data), o);
  const nlohmann::json j = {{"model", req.score},
                            {"data", req.data},
                            {"fingerprint", fingerprint},
                            {"windows", s.windows},
                            {"val_x0_mse", s.loss},
                            {"baseline_repeat_last", s.baseline},
                            {"ratio", s.loss / s.baseline}};
  std::printf("%s\n", j.dump(2).c_str());
}

bool run_train(const TrainRequest& req) {
  const std::string ckpt = req.out + "/checkpoint.safetensors", run_path = req.out + "/run.json";
  const std::string log = req.out + "/log.csv", model = req.out + "/model.safetensors";
  HOI_CHECK(req.resume || !fs::exists(ckpt), req.out,
            " already holds a training run; pass --resume to continue it or choose another --out");
  HOI_CHECK(!req.resume || fs::exists(ckpt), ckpt, ": no checkpoint to resume");
  fs::create_directories(req.out);

  train::TrainingData data = train::TrainingData::load(
      req.data, [&](const std::string& object) { return resolve_object(req.data, object); });
  std::fprintf(stderr, "data: %zu train and %zu val sequences, fingerprint %s\n", data.train().size(),
               data.val().size(), data.fingerprint().c_str());

  RunSettings run;
  std::unique_ptr<train::Trainer> tr;
  if (req.resume) {
    run = read_run(run_path);
    tr = train::Trainer::resume(ckpt, std::move(data));
    std::fprintf(stderr, "resuming %s at step %lld\n", ckpt.c_str(),
                 static_cast<long long>(tr->steps_done()));
  } else if (!req.init.empty()) {
    run = {"init " + req.init, *req.steps, kFineTuneInterval, kFineTuneInterval};
    tr = train::Trainer::fine_tune(req.init, std::move(data),
                                   {.batch = req.batch, .seed = req.seed, .lr = req.lr});
    std::fprintf(stderr, "continuing %s (%s steps before)\n", req.init.c_str(),
                 std::to_string(tr->prior_steps()).c_str());
  } else {
    train::Preset p = train::training_preset(req.preset.value_or("tiny"));
    if (req.batch) p.train.batch = *req.batch;
    if (req.seed) p.train.seed = *req.seed;
    if (req.lr) p.train.lr = *req.lr;
    run = {req.preset.value_or("tiny"), p.steps, p.val_every, p.checkpoint_every};
    std::fprintf(stderr, "fitting the normaliser on %lld windows\n",
                 static_cast<long long>(p.train.normalizer_windows));
    tr = train::Trainer::create(std::move(data), p.model, p.train);
  }
  if (req.steps) run.steps = *req.steps;
  if (req.val_every) run.val_every = *req.val_every;
  if (req.checkpoint_every) run.checkpoint_every = *req.checkpoint_every;
  write_run(run_path, run);
  std::fprintf(stderr, "preset %s: %lld parameters, batch %lld, %lld steps\n", run.preset.c_str(),
               static_cast<long long>(tr->params().layout().trainable_size()),
               static_cast<long long>(tr->options().batch), static_cast<long long>(run.steps));

  ProgressBar bar("train", run.steps, "step");
  train::RunOptions ro;
  ro.steps = run.steps;
  ro.val_every = run.val_every;
  ro.checkpoint_every = run.checkpoint_every;
  ro.checkpoint = ckpt;
  ro.log = log;
  ro.model = model;
  ro.on_step = [&](const train::Progress& p) {
    char note[96];
    if (p.val >= 0)
      std::snprintf(note, sizeof note, "loss %.4f val %.4f", p.loss, p.val);
    else
      std::snprintf(note, sizeof note, "loss %.4f", p.loss);
    bar.update(p.step, p.mean_seconds, note);
  };
  ro.on_message = [&](const std::string& m) { bar.print(m); };
  g_stop = false;
  ro.should_stop = [] { return g_stop.load(); };
  const auto previous = std::signal(SIGINT, on_interrupt);
  bool done = false;
  try {
    done = train::run_training(*tr, ro);
  } catch (...) {
    std::signal(SIGINT, previous);
    throw;
  }
  std::signal(SIGINT, previous);
  bar.finish();
  if (req.plot) plot(log, req.out + "/curves.png");
  return done;
}

}  // namespace hoidini::api
