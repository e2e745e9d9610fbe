// `hoidini train`: trains a CPHOI model on an interaction dataset (core/data/sequence.h) into an
// output folder (docs/training.md):
//   checkpoint.safetensors  everything a bit-identical continuation needs (--resume)
//   run.json                the run's preset, step target and intervals (read back by --resume)
//   log.csv                 step,train_loss,val_loss,val_loss_ema,val_baseline,lr,seconds
//   curves.png              the curves of log.csv (scripts/plot_training.py, when matplotlib is there)
//   model.safetensors       the EMA model (nn/model_file.h), written when the run reaches its steps
// Ctrl-C stops after the current step with a checkpoint (exit 130). --init MODEL continues a
// released model file in a fresh run (a fine-tune); --score MODEL scores a model file on DIR's val
// split instead (the run's validation: x0 loss and the repeat-last baseline) as one JSON object.
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <nlohmann/json.hpp>

#include "args.h"
#include "commands.h"
#include "data_paths.h"
#include "dataset_objects.h"
#include "interrupt.h"
#include "nn/atomic_file.h"
#include "nn/check.h"
#include "object_library.h"
#include "progress_bar.h"
#include "train/presets.h"
#include "train/trainer.h"

namespace hoidini::cli {

namespace {

namespace fs = std::filesystem;

struct TrainFlags {
  std::string data, out, score, init;
  std::optional<std::string> preset;  // default "tiny" for a fresh run
  std::optional<int64_t> steps, batch, val_every, checkpoint_every;
  std::optional<uint64_t> seed;
  std::optional<double> lr;
  bool resume = false, no_plot = false, refit_unseen = false;
  api::DataOverrides paths;
};

Args train_args(TrainFlags& f) {
  Args a("usage: hoidini train --data DIR --out DIR [options]\n"
         "       hoidini train --init MODEL --data DIR --out DIR --steps N [options]\n"
         "       hoidini train --score MODEL --data DIR [--seed S] [--batch B]");
  a.option("--data", f.data, "DIR", "the dataset (hoidini synthesize, hoidini grab-import)")
      .option("--out", f.out, "DIR", "gets checkpoint, run.json, log.csv, curves.png and model.safetensors")
      .option("--preset", f.preset, "NAME", "tiny (default) or embedded (train/presets.h)")
      .option("--steps", f.steps, "N", "optimiser steps (default: the preset's)")
      .option("--batch", f.batch, "B", "windows per step (default: the preset's)")
      .option("--seed", f.seed, "S", "seed of the initialisation and the batches")
      .option("--lr", f.lr, "X", "peak learning rate")
      .option("--val-every", f.val_every, "N", "validation interval in steps, 0 for none")
      .option("--checkpoint-every", f.checkpoint_every, "N",
              "checkpoint interval in steps, 0 for the end only")
      .flag("--resume", f.resume, "continue the folder's checkpoint (its preset, batch, seed and lr)")
      .flag("--no-plot", f.no_plot, "do not plot curves.png")
      .option("--init", f.init, "MODEL", "continue a released model file in a fresh run (a fine-tune)")
      .flag("--refit-unseen", f.refit_unseen,
            "with --init: features the model never saw vary but DIR does get DIR's statistics "
            "(docs/training.md)")
      .option("--score", f.score, "MODEL", "score a model file on DIR's val split instead of training")
      .option("--data-dir", f.paths.data_dir, "DIR",
              "the data folder: objects, scripts (default: the install's)");
  return a;
}

// The combinations that make no sense, as UsageError.
void check_flags(const TrainFlags& r) {
  const auto at_least = [](const char* name, const auto& v, int64_t min) {
    if (v && static_cast<int64_t>(*v) < min)
      throw UsageError(std::string(name) + " must be >= " + std::to_string(min) + ", got " + std::to_string(*v));
  };
  at_least("--steps", r.steps, 1), at_least("--batch", r.batch, 1);
  at_least("--val-every", r.val_every, 0), at_least("--checkpoint-every", r.checkpoint_every, 0);
  if (r.lr && !(*r.lr > 0)) throw UsageError("--lr must be positive");
  if (r.preset) {
    try {
      train::training_preset(*r.preset);  // names the presets when unknown
    } catch (const Error& e) {
      throw UsageError(e.what());
    }
  }
  if (!r.score.empty()) {
    if (r.data.empty()) throw UsageError("--score MODEL needs --data DIR");
    if (!r.out.empty() || r.resume || r.preset || r.steps || r.lr || r.val_every || r.checkpoint_every)
      throw UsageError("--score MODEL takes only --data, --seed and --batch");
    return;
  }
  if (r.data.empty() || r.out.empty()) throw UsageError("--data DIR and --out DIR are required");
  if (!r.init.empty()) {
    if (r.resume) throw UsageError("--init MODEL starts a run; continue it later with --resume alone");
    if (r.preset) throw UsageError("--init MODEL takes the model's configuration; --preset does not apply");
    if (!r.steps) throw UsageError("--init MODEL needs --steps N (the fine-tune's own steps)");
  } else if (r.refit_unseen) {
    throw UsageError("--refit-unseen applies to a fine-tune's start (--init MODEL) only");
  }
  if (r.resume && (r.preset || r.batch || r.seed || r.lr))
    throw UsageError("--preset, --batch, --seed and --lr are fixed by the checkpoint; --resume takes none of them");
}

// Validation and checkpoints of a fine-tune (--init), unless given: the embedded preset's.
constexpr int64_t kFineTuneInterval = 500;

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
  const nlohmann::json j = {
      {"preset", r.preset}, {"steps", r.steps}, {"val_every", r.val_every}, {"checkpoint_every", r.checkpoint_every}};
  nn::write_file_atomically(path, [&](std::ostream& o) { o << j.dump(2) << '\n'; });
}

// The plot is optional: a machine without matplotlib still trains.
void plot(const std::string& scripts, const std::string& log, const std::string& png) {
  const std::string cmd = "/usr/bin/python3 '" + scripts + "/plot_training.py' '" + log + "' '" + png + "' > /dev/null 2>&1";
  if (std::system(cmd.c_str()) == 0)
    std::fprintf(stderr, "curves: %s\n", png.c_str());
  else
    std::fprintf(stderr, "curves: not plotted (needs /usr/bin/python3 with matplotlib, scripts/install-deps)\n");
}

train::TrainingData load_data(const std::string& dir, const api::ObjectLibrary& objects) {
  return train::TrainingData::load(
      dir, [&](const std::string& object) { return dataset_object_path(objects, dir, object); });
}

void run_score(const TrainFlags& req, const api::ObjectLibrary& objects) {
  train::TrainingData data = load_data(req.data, objects);
  const std::string fingerprint = data.fingerprint();
  train::TrainOptions o;  // validation reads only the seed, the batch and the window count
  if (req.seed) o.seed = *req.seed;
  if (req.batch) o.batch = *req.batch;
  const train::ModelScore s = train::Trainer::score_model(req.score, std::move(data), o);
  const nlohmann::json j = {{"model", req.score},    {"data", req.data},         {"fingerprint", fingerprint},
                            {"windows", s.windows},  {"val_x0_mse", s.loss},     {"baseline_repeat_last", s.baseline},
                            {"ratio", s.loss / s.baseline}};
  std::printf("%s\n", j.dump(2).c_str());
}

// The trainer of a fresh run, a fine-tune or a resumed run, and the run's settings.
std::unique_ptr<train::Trainer> make_trainer(const TrainFlags& req, train::TrainingData data, RunSettings& run,
                                             const std::string& ckpt) {
  if (req.resume) {
    run = read_run(req.out + "/run.json");
    auto tr = train::Trainer::resume(ckpt, std::move(data));
    std::fprintf(stderr, "resuming %s at step %lld\n", ckpt.c_str(), static_cast<long long>(tr->steps_done()));
    return tr;
  }
  if (!req.init.empty()) {
    run = {"init " + req.init, *req.steps, kFineTuneInterval, kFineTuneInterval};
    auto tr = train::Trainer::fine_tune(
        req.init, std::move(data),
        {.batch = req.batch, .seed = req.seed, .lr = req.lr, .refit_unseen = req.refit_unseen});
    std::fprintf(stderr, "continuing %s (%s steps before)\n", req.init.c_str(), std::to_string(tr->prior_steps()).c_str());
    if (req.refit_unseen)
      std::fprintf(stderr, "refit the statistics of %lld features the model never saw vary\n",
                   static_cast<long long>(tr->refit_features()));
    return tr;
  }
  train::Preset p = train::training_preset(req.preset.value_or("tiny"));
  if (req.batch) p.train.batch = *req.batch;
  if (req.seed) p.train.seed = *req.seed;
  if (req.lr) p.train.lr = *req.lr;
  run = {req.preset.value_or("tiny"), p.steps, p.val_every, p.checkpoint_every};
  std::fprintf(stderr, "fitting the normaliser on %lld windows\n", static_cast<long long>(p.train.normalizer_windows));
  return train::Trainer::create(std::move(data), p.model, p.train);
}

// Returns true when the run reached its steps (false when interrupted).
bool run_train(const TrainFlags& req, const api::DataPaths& paths, const api::ObjectLibrary& objects) {
  const std::string ckpt = req.out + "/checkpoint.safetensors", run_path = req.out + "/run.json";
  const std::string log = req.out + "/log.csv", model = req.out + "/model.safetensors";
  HOI_CHECK(req.resume || !fs::exists(ckpt), req.out,
            " already holds a training run; pass --resume to continue it or choose another --out");
  HOI_CHECK(!req.resume || fs::exists(ckpt), ckpt, ": no checkpoint to resume");
  fs::create_directories(req.out);
  train::TrainingData data = load_data(req.data, objects);
  std::fprintf(stderr, "data: %zu train and %zu val sequences, fingerprint %s\n", data.train().size(),
               data.val().size(), data.fingerprint().c_str());
  RunSettings run;
  const std::unique_ptr<train::Trainer> tr = make_trainer(req, std::move(data), run, ckpt);
  if (req.steps) run.steps = *req.steps;
  if (req.val_every) run.val_every = *req.val_every;
  if (req.checkpoint_every) run.checkpoint_every = *req.checkpoint_every;
  write_run(run_path, run);
  std::fprintf(stderr, "preset %s: %lld parameters, batch %lld, %lld steps\n", run.preset.c_str(),
               static_cast<long long>(tr->params().layout().trainable_size()),
               static_cast<long long>(tr->options().batch), static_cast<long long>(run.steps));

  ProgressBar bar("train", run.steps, "step");
  train::RunOptions ro;
  ro.steps = run.steps, ro.val_every = run.val_every, ro.checkpoint_every = run.checkpoint_every;
  ro.checkpoint = ckpt, ro.log = log, ro.model = model;
  ro.on_step = [&](const train::Progress& p) {
    char note[96];
    if (p.val >= 0)
      std::snprintf(note, sizeof note, "loss %.4f val %.4f", p.loss, p.val);
    else
      std::snprintf(note, sizeof note, "loss %.4f", p.loss);
    bar.update(p.step, p.mean_seconds, note);
  };
  ro.on_message = [&](const std::string& m) { bar.print(m); };
  api::CancelToken stop;
  ro.should_stop = [&stop] { return stop.cancelled(); };
  bool done = false;
  {
    const InterruptScope interrupt(stop);
    done = train::run_training(*tr, ro);
  }
  bar.finish();
  if (!req.no_plot) plot(paths.scripts, log, req.out + "/curves.png");
  return done;
}

}  // namespace

int train_command(const Words& words) {
  TrainFlags f;
  Args args = train_args(f);
  if (const std::optional<int> code = parse_command(args, words, "train", [&] { check_flags(f); })) return *code;
  try {
    const api::DataPaths paths = api::resolve_data_paths(f.paths);
    const api::ObjectLibrary objects = api::ObjectLibrary::open(paths.objects);
    if (!f.score.empty()) {
      run_score(f, objects);
      return 0;
    }
    return run_train(f, paths, objects) ? 0 : 130;  // 130: stopped by Ctrl-C, as a shell reports it
  } catch (const std::exception& e) {
    return failure("train", e.what(), 1);
  }
}

}  // namespace hoidini::cli
