// Sampling the CPHOI model: the DDIM chain (eta = 0, spec 6.3) and the autoregressive rollout of
// spec 8.
//
// DDIM runs t = T-1, ..., 0. Each step predicts x0_hat = D(x_t, t) and moves to
//   x_{t-1} = A_t x_t + B_t x0_hat,  A_t = sqrt(1 - abar_{t-1}) / sqrt(1 - abar_t),
//                                    B_t = sqrt(abar_{t-1}) - A_t sqrt(abar_t),
// which is sqrt(abar_{t-1}) x0_hat + sqrt(1 - abar_{t-1}) eps_hat with
// eps_hat = (x_t - sqrt(abar_t) x0_hat) / sqrt(1 - abar_t) and abar_{-1} = 1 (so A_0 = 0, B_0 = 1:
// the chain returns x0_hat of its last step). The chain is linear in (x_t, x0_hat) per step, so its
// derivative with respect to z = x_{T-1}'s input is the product of these steps with the denoiser's
// Jacobians (what DNO differentiates).
//
// The rollout generates segments of pred_len frames after a context_len prefix: the first prefix is
// given (start_state.h), segment k > 0 continues from the last context_len frames of the previous
// segment's output. Before each segment the root-transform token is recomputed from the buffer so
// far (decoded with the sample's processor transform, frame len - context_len: repr::root_transform).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "diffusion/schedule.h"
#include "nn/cphoi.h"
#include "nn/guided_denoiser.h"
#include "repr/normalizer.h"

namespace hoidini::diffusion {

// One DDIM step at timestep t: x_{t-1} = a x_t + b x0_hat.
struct DdimStep {
  int64_t t;
  double a, b;
};
// The T steps in the order they run (t = T-1 first).
std::vector<DdimStep> ddim_steps(const Schedule& s);

// Thrown when SampleHooks::cancelled returns true.
class Cancelled : public Error {
 public:
  using Error::Error;
};

struct SampleHooks {
  // After every denoiser step: `step` (1..total) of the `total` = T steps of segment `segment` are done.
  std::function<void(int64_t segment, int64_t step, int64_t total)> progress;
  // Checked before every denoiser step; true stops the work with Cancelled.
  std::function<bool()> cancelled;
};

// The x0 prediction of one step: x0 [B, P, F] from x_t [B, P, F] at timestep t.
template <class T>
using Denoise = std::function<void(View<T> x0, CView<T> x_t, int64_t t)>;

// A guided denoiser with a fixed prefix [B, C, F]; its calls use `arena` for scratch (released after each).
template <class T>
Denoise<T> guided_denoise(const nn::GuidedDenoiser<T>& den, CView<T> prefix, nn::Arena& arena);

// z = x_{T-1}'s input [B, P, F] -> out [B, P, F], the last step's x0_hat. `segment` is passed to the hooks.
template <class T>
void ddim_sample(View<T> out, CView<T> z, const Schedule& schedule, const Denoise<T>& denoise,
                 const SampleHooks& hooks = {}, int64_t segment = 0);

// ---- the rollout ----------------------------------------------------------------------------------

// What the rollout needs of a model, for a batch of B samples.
template <class T>
class SegmentModel {
 public:
  virtual ~SegmentModel() = default;
  virtual int64_t batch() const = 0;
  virtual int64_t context_len() const = 0;
  virtual int64_t pred_len() const = 0;
  virtual int64_t features() const = 0;
  // The root-transform condition of every sample for the segments that follow: tfm [B, 4, 4].
  virtual void set_root_transforms(CView<T> tfm) = 0;
  // x0 [B, P, F] from x_t [B, P, F] after prefix [B, C, F] at timestep t.
  virtual void denoise(View<T> x0, CView<T> x_t, CView<T> prefix, int64_t t) = 0;
};

// Replaces the root-transform token of every memory row (row r takes sample rows.source[r]'s
// transform of tfm [B, 4, 4]) and its keys and values in every layer, as encode_condition would have
// built them. Inference memories only (not recorded for training).
template <class T>
void set_root_transforms(const nn::Cphoi<T>& net, nn::CphoiMemory<T>& mem, CView<T> tfm, nn::Arena& scratch);

// The CPHOI network with classifier-free guidance (spec 5.9) on a memory built once per job with
// MemoryRows::guided(B) (or plain(B) for a scale of 1); the root-transform tokens are updated in place.
template <class T>
class CphoiSegmentModel final : public SegmentModel<T> {
 public:
  // net, mem and arena outlive the model.
  CphoiSegmentModel(const nn::Cphoi<T>& net, nn::CphoiMemory<T>& mem, double guidance, nn::Arena& arena);
  int64_t batch() const override { return den_.batch(); }
  int64_t context_len() const override { return net_.config().context_len; }
  int64_t pred_len() const override { return net_.config().pred_len; }
  int64_t features() const override { return net_.config().n_feats; }
  void set_root_transforms(CView<T> tfm) override;
  void denoise(View<T> x0, CView<T> x_t, CView<T> prefix, int64_t t) override;
  // What a differentiating sampler (chain_grad.h) needs: the guided denoiser with the current root
  // transforms, and the arena its calls use.
  const nn::GuidedDenoiser<T>& guided() const { return den_; }
  nn::Arena& arena() const { return arena_; }

 private:
  const nn::Cphoi<T>& net_;
  nn::CphoiMemory<T>& mem_;
  nn::GuidedDenoiser<T> den_;
  nn::Arena& arena_;
};

// Segments for n_frames output frames counting the prefix: ceil((n_frames - context) / pred).
int64_t rollout_segments(int64_t n_frames, int64_t context_len, int64_t pred_len);

// The noise of one segment: sample b's P * F values are standard normals of
// nn::Rng(noise_seed(seed, segment, b)), drawn in row-major (frame, feature) order. A sample's noise
// depends on (seed, segment, b) only: not on the batch size or on other segments.
uint64_t noise_seed(uint64_t seed, int64_t segment, int64_t sample);
template <class T>
void segment_noise(View<T> z, uint64_t seed, int64_t segment);
// The same with sample b's seed seeds[b] (noise_seed(seeds[b], segment, b)).
template <class T>
void segment_noise(View<T> z, const std::vector<uint64_t>& seeds, int64_t segment);

struct RolloutOptions {
  int64_t n_frames = 115;  // output frames, the prefix included (> context_len)
  uint64_t seed = 0;
  std::vector<uint64_t> sample_seeds;  // sample b's noise seed; empty: `seed` for every sample
  SampleHooks hooks;
};

// What a segment's sampler is given. `history` holds every sample's buffer [B, capacity, F]
// (normalised) with frames [0, start) filled: the prefix and the earlier segments' outputs.
template <class T>
struct SegmentInput {
  int64_t segment = 0;
  int64_t start = 0;  // the absolute index of the segment's first frame (the prefix counts)
  CView<T> noise;     // z [B, P, F], segment_noise of the rollout's seed
  CView<T> window;    // the segment's prefix [B, C, F]: frames [start - C, start)
  CView<T> history;   // [B, capacity, F]
};
// Writes the segment's sample out [B, P, F]; called after the root transforms of the segment are set.
// An empty sampler is plain DDIM (ddim_sample with the model's denoiser); DNO and classifier
// guidance (core/dno) are samplers too.
template <class T>
using SegmentSampler = std::function<void(View<T> out, const SegmentInput<T>& in)>;

template <class T>
struct Rollout {
  int64_t batch = 0, frames = 0, segments = 0;
  std::vector<T> features;   // [B, frames, F] normalised; the given prefix first
  std::vector<T> root_tfms;  // [B, segments, 4, 4]: the root-transform condition of each segment
};

// prefix [B, C, F] normalised features; decode_tfm [B, 4, 4] each sample's processor transform of
// its first prefix frame (spec 3.4 tfms[start]); the normaliser de-normalises before decoding.
template <class T>
Rollout<T> rollout(SegmentModel<T>& model, const Schedule& schedule, const repr::Normalizer& normalizer,
                   CView<T> prefix, CView<T> decode_tfm, const RolloutOptions& options,
                   const SegmentSampler<T>& sampler = {});

}  // namespace hoidini::diffusion
