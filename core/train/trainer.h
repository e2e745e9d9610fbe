// Training the CPHOI denoiser (spec 6.2, 7): the x0 objective on windows of context + pred frames,
// AdamW, an EMA of the weights, a fixed validation set, resumable checkpoints and the released model.
//
// One step: B windows drawn uniformly over the train split's windows, each plane-augmented (p 0.5),
// encoded, normalised, with the root transform of its first frame, a fresh point cloud (n_points
// area-weighted samples, rotated/jittered with p 0.3 each) and its prompt (text zeroed with
// p = cond_mask_prob); t ~ U{0..T-1} and noise on the predicted frames only (the prefix stays clean);
// forward with a tape, loss = mean over the batch of the per-sample MSE over pred_len x 721; full
// backward (decoder, memory, PointNet++, compact text encoder); AdamW; EMA update.
//
// Randomness: every random choice is a counter-based function of (training seed, step, sample) (or
// (seed, purpose, index) for the initialisation, the normaliser and the validation set), so the
// whole "RNG state" of a run is its seed and its step count, samples can be prepared in parallel,
// and a resumed run is bit-identical to an uninterrupted one (for a fixed thread count: Eigen's GEMM
// blocking depends on it).
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "data/windows.h"
#include "nn/cphoi_config.h"
#include "nn/param_store.h"
#include "repr/normalizer.h"
#include "train/training_data.h"

namespace hoidini::train {

struct TrainOptions {
  int64_t batch = 32;
  double lr = 1e-4, beta1 = 0.9, beta2 = 0.999, adam_eps = 1e-8, weight_decay = 0;  // spec 7.1
  double ema = 0.9999;                                                              // avg_model_beta
  uint64_t seed = 42;
  int64_t normalizer_windows = 2048;  // spec 4: >= 2000 augmented windows (32 batches of 64)
  int64_t val_windows = 64;           // fixed validation windows (fewer when the val split is small)
  int64_t vocab_size = 4096;          // at most, built from the training prompts
  data::PlaneAugmentOptions plane;
  data::CloudAugmentOptions cloud;

  void validate() const;
  std::string to_json() const;
  // Every key is required (as for the model config).
  static TrainOptions from_json(const std::string& json);
};

// What a fine-tune may change of the training options a model file records.
struct FineTuneOverrides {
  std::optional<int64_t> batch;
  std::optional<uint64_t> seed;
  std::optional<double> lr;
  // Features the model never saw vary (a frozen std, repr/normalizer.h) but the new data does take
  // the new data's mean and std, and the input projection's weights from them start at zero, so
  // the model starts as it was and learns them (docs/training.md "Fine-tuning onto new features").
  bool refit_unseen = false;
};

struct Validation {
  double live = 0, ema = 0;  // x0 loss of the live and the EMA weights
};

// A model file's x0 loss on a dataset's validation windows, next to the repeat-last baseline.
struct ModelScore {
  double loss = 0, baseline = 0;
  int64_t windows = 0;
};

class Trainer {
 public:
  // A fresh run: the vocabulary from the training prompts, PyTorch's default initialisation, the
  // normaliser fitted on options.normalizer_windows augmented windows (predicted frames only).
  static std::unique_ptr<Trainer> create(TrainingData data, nn::CphoiConfig model,
                                         const TrainOptions& options);
  // Continues a checkpoint; the data must have the fingerprint it was trained on.
  static std::unique_ptr<Trainer> resume(const std::string& checkpoint, TrainingData data);
  // Continues a released model file on data: its config, vocabulary, normaliser and EMA weights (live
  // and EMA start equal), a fresh AdamW (a model file holds no optimiser state) and step 0. The
  // model's own steps and seconds stay in the provenance (trained_steps counts both runs).
  // Training options are the model's own (its provenance) with seed + 1, so the batches are new draws
  // rather than a replay of its first run's; the overrides replace batch, seed or learning rate.
  static std::unique_ptr<Trainer> fine_tune(const std::string& model, TrainingData data,
                                            const FineTuneOverrides& overrides = {});
  // Scores a released model file (its weights and normaliser) on data's val split exactly as
  // validate() scores a run, with options' seed, batch and val_windows choosing the windows: how a
  // shipped model is checked against data it was not trained on. Throws Error when data has no
  // validation window or the model is not one this trainer could have written.
  static ModelScore score_model(const std::string& model, TrainingData data, const TrainOptions& options);
  ~Trainer();

  // One optimisation step; returns the batch's training loss.
  double step();
  int64_t steps_done() const;
  // The starting model's steps for a fine-tune (0 for a run from scratch).
  int64_t prior_steps() const;
  // The features a fine-tune's refit_unseen gave new statistics (0 otherwise).
  int64_t refit_features() const;

  // Validation on the fixed windows (eval mode: no dropout, BatchNorm running statistics; fixed t,
  // noise, point clouds and FPS starts per window, so values are comparable across steps and runs).
  bool has_validation() const;
  int64_t validation_windows() const;
  Validation validate();
  // The loss of predicting the last clean prefix frame for every predicted frame (normalised space),
  // on the same windows: what a useful model must clearly beat.
  double baseline() const;

  // Everything a bit-identical continuation needs, written atomically.
  void save_checkpoint(const std::string& path) const;
  // EMA weights + normaliser + config + vocabulary + provenance (nn/model_file.h).
  void write_model(const std::string& path) const;

  const nn::CphoiConfig& model_config() const;
  const TrainOptions& options() const;
  const repr::Normalizer& normalizer() const;
  const nn::ParamStore<float>& params() const;
  const nn::ParamStore<float>& ema_params() const;
  const TrainingData& data() const;
  // Wall time spent in steps and validation, summed over resumed runs (kept by the caller's loop).
  double seconds() const;
  void add_seconds(double s);
  // The mean training loss of the last (up to 100) steps and the last validation, for provenance.
  double recent_train_loss() const;

 private:
  struct State;
  explicit Trainer(std::unique_ptr<State> s);
  std::unique_ptr<State> s_;
};

// The loop around a Trainer: validation, the CSV log, checkpoints, progress and stopping.
struct Progress {
  int64_t step = 0, total = 0;
  double loss = 0;          // this step's training loss
  double val = -1;          // the last validation loss (live weights), < 0 before the first
  double step_seconds = 0;  // this step's wall time
  double mean_seconds = 0;  // mean step time of this run
};

struct RunOptions {
  int64_t steps = 1000;             // total steps of the run (a resumed run continues up to it)
  int64_t val_every = 500;          // 0: only at the end
  int64_t checkpoint_every = 1000;  // 0: only at the end
  std::string checkpoint;           // path of the checkpoint file (required)
  std::string log;                  // CSV: step,train_loss,val_loss,val_loss_ema,val_baseline,lr,seconds
  std::string model;                // the released model file, written at the end (empty: not written)
  std::function<void(const Progress&)> on_step;
  std::function<void(const std::string&)> on_message;  // one-line notices
  std::function<bool()> should_stop;                   // checked after every step: stops with a checkpoint
};

// Runs until trainer.steps_done() == options.steps (or should_stop). A fresh log starts with its
// header; a resumed one keeps its rows up to the trainer's step and continues after them. Returns
// true when the run completed (the model file was written).
bool run_training(Trainer& trainer, const RunOptions& options);

}  // namespace hoidini::train
