// `hoidini train`: trains a CPHOI model on an interaction dataset (core/data/sequence.h) into an
// output folder:
//   checkpoint.safetensors  everything a bit-identical continuation needs (--resume)
//   run.json                the run's preset, step target and intervals (read back by --resume)
//   log.csv                 step,train_loss,val_loss,val_loss_ema,val_baseline,lr,seconds
//   curves.png              the curves of log.csv (scripts/plot_training.py, when matplotlib is there)
//   model.safetensors       the EMA model (nn/model_file.h), written when the run reaches its steps
// Ctrl-C stops after the current step with a checkpoint.
// `hoidini train --init MODEL --steps N` continues a released model file in a fresh run (its config,
// vocabulary, normaliser and weights; a fresh optimiser; its training options unless given).
// `hoidini train --score MODEL --data DIR` instead scores a model file on DIR's val split (the
// run's validation: x0 loss and the repeat-last baseline) and prints one JSON object.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace hoidini::api {

struct TrainRequest {
  std::string data, out;
  std::string score;  // a model file to score instead of training (--score)
  std::string init;   // a model file to continue training from (--init; a fine-tune)
  std::optional<std::string> preset;  // default "tiny" for a fresh run
  std::optional<int64_t> steps, batch, val_every, checkpoint_every;
  std::optional<uint64_t> seed;
  std::optional<double> lr;
  bool resume = false;
  bool plot = true;
};

// Parses the arguments after "train"; throws Error with a one-line message on bad input.
TrainRequest parse_train_args(const std::vector<std::string>& args);

// A dataset's object name -> its mesh: a library object (object_library.h), else a mesh path
// (relative to the dataset folder). Throws Error when it is neither.
std::string resolve_object(const std::string& dataset_dir, const std::string& object);

// Runs the request; progress on stderr. Returns true when the run reached its steps (false when
// interrupted). Throws Error with a one-line message.
bool run_train(const TrainRequest& request);

// Scores request.score on request.data's val split (request.seed and request.batch choose the
// windows); prints {"model", "data", "fingerprint", "windows", "val_x0_mse", "baseline_repeat_last",
// "ratio"} on stdout. Throws Error with a one-line message.
void run_score(const TrainRequest& request);

}  // namespace hoidini::api
