// Diffusion Noise Optimisation (spec 9.2): Adam on the noise z of one segment, steered by a task
// loss computed on the sample of z (the caller's Task: typically DdimChain + decode + the phase's
// losses, with their backward). Per step i of N:
//   lr_i = lr * warm(i) * cosine(i),  warm(i) = min(i / W, 1),  cosine(i) = (cos(pi i / N) + 1) / 2;
//   L = sum_b [ task_b(z) + diff_penalty * ||z_b - z0_b||_2 + decorrelate * R(z_b) ];
//   g_b = dL/dz_b / ||dL/dz_b||_2   (per sample, over all its entries; no clipping);
//   Adam step (betas 0.9 / 0.999, eps 1e-8, no weight decay) at lr_i;
//   z += perturb_scale * lr_i / lr * N(0, I).
// Samples are independent: per-sample normalisation, element-wise Adam, and noise streams that
// depend on (seed, step, sample) only, so a sample's result does not depend on its batch.
// The result is the final z (its sample is the caller's: one more chain forward).
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "nn/rng.h"
#include "nn/tensor.h"

namespace hoidini::dno {

using nn::CView;
using nn::View;

struct DnoOptions {
  int64_t steps = 350;  // N
  double lr = 0.9;
  int64_t warmup = 20;  // W
  double perturb_scale = 1e-6;
  double diff_penalty = 1e-6;
  double decorrelate = 1000;
  // Stop (before the update) once every sample's task loss is at most this; unset: run all N steps.
  std::optional<double> loss_stop;
  uint64_t seed = 0;  // the perturbation and the decorrelation padding
  void validate() const;
};

// warm(i) * cosine(i) of spec 9.2.
double lr_factor(int64_t step, int64_t steps, int64_t warmup);

// The regularisers of one sample z [P, F] started at z0 [P, F]: diff_penalty * ||z - z0||_2 +
// decorrelate * R(z) (R of decorrelation.h, its padding from pad). Adds their gradient to grad
// [P, F]; the unweighted ||z - z0|| and R go to diff and decorrelation. Returns the weighted sum.
template <class T>
double regularizers(CView<T> z, CView<T> z0, const DnoOptions& options, nn::Rng& pad, View<T> grad,
                    double& diff, double& decorrelation);

// The task: per-sample losses of z [B, P, F] (losses.size() == B on return) and the gradient of their
// sum with respect to z, written into grad [B, P, F].
template <class T>
using Task = std::function<void(CView<T> z, std::vector<double>& losses, View<T> grad)>;

struct DnoStep {
  int64_t step = 0, steps = 0;  // step is 1-based: this many are done
  double lr = 0;
  std::vector<double> task, diff, decorrelation;  // per sample, the (unweighted) terms at this step
};

struct DnoHooks {
  std::function<void(const DnoStep&)> progress;  // after every step
  std::function<bool()> cancelled;               // before every step; true throws diffusion::Cancelled
};

template <class T>
struct DnoResult {
  std::vector<T> z;                // [B, P, F] after the last update
  int64_t steps_run = 0;           // < options.steps when loss_stop ended the run
  std::vector<double> last_task;   // per sample, at the last step evaluated
};

template <class T>
DnoResult<T> optimize(CView<T> z0, const Task<T>& task, const DnoOptions& options, const DnoHooks& hooks = {});

}  // namespace hoidini::dno
