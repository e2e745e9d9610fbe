#include "diffusion/sampler.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "nn/attention.h"
#include "nn/embeddings.h"
#include "nn/rng.h"
#include "repr/features.h"

namespace hoidini::diffusion {

std::vector<DdimStep> ddim_steps(const Schedule& s) {
  std::vector<DdimStep> steps;
  for (int64_t t = s.steps() - 1; t >= 0; --t) {
    const double ab = s.alpha_bar_at(t), ab_prev = s.alpha_bar_at(t - 1);
    const double a = std::sqrt(1.0 - ab_prev) / std::sqrt(1.0 - ab);
    steps.push_back({t, a, std::sqrt(ab_prev) - a * std::sqrt(ab)});
  }
  return steps;
}

template <class T>
Denoise<T> guided_denoise(const nn::GuidedDenoiser<T>& den, CView<T> prefix, nn::Arena& arena) {
  return [&den, prefix, &arena](View<T> x0, CView<T> x_t, int64_t t) {
    den.forward(x0, x_t, prefix, t, arena, nullptr);
  };
}

template <class T>
void ddim_sample(View<T> out, CView<T> z, const Schedule& schedule, const Denoise<T>& denoise,
                 const SampleHooks& hooks, int64_t segment) {
  nn::check_shape(out.shape, z.shape, "DDIM output");
  const int64_t n = z.numel();
  std::vector<T> x(z.begin(), z.end()), x0(n);
  const View<T> xv(x.data(), z.shape), x0v(x0.data(), z.shape);
  const std::vector<DdimStep> steps = ddim_steps(schedule);
  for (size_t k = 0; k < steps.size(); ++k) {
    if (hooks.cancelled && hooks.cancelled()) throw Cancelled("sampling cancelled");
    const DdimStep& s = steps[k];
    denoise(x0v, xv, s.t);
    const T a = T(s.a), b = T(s.b);
    for (int64_t i = 0; i < n; ++i) x[i] = a * x[i] + b * x0[i];
    if (hooks.progress)
      hooks.progress(segment, static_cast<int64_t>(k) + 1, static_cast<int64_t>(steps.size()));
  }
  // The last step has a = 0, b = 1: x0_hat itself, also when x_t holds non-finite values.
  std::copy(x0.begin(), x0.end(), out.begin());
}

template <class T>
void set_root_transforms(const nn::Cphoi<T>& net, nn::CphoiMemory<T>& mem, CView<T> tfm, nn::Arena& scratch) {
  HOI_CHECK(!mem.recorded, "root transforms: a recorded (training) memory cannot be updated in place");
  const nn::CphoiW<T>& w = net.weights();
  const int64_t d = net.config().latent_dim, R = mem.rows.size(), B = tfm.shape[0];
  nn::check_shape(tfm.shape, nn::Shape{B, 4, 4}, "root transforms");
  HOI_CHECK(static_cast<int64_t>(mem.kv.size()) == net.config().layers && mem.tokens.shape.rank == 3 &&
                mem.tokens.shape[0] == R && mem.tokens.shape[2] == d,
            "root transforms: the memory was not built by this model");
  for (int64_t s : mem.rows.source)
    HOI_CHECK(s >= 0 && s < B, "root transforms: memory row of sample ", s, " but ", B, " transforms");
  nn::ArenaScope scope(scratch);
  View<T> feat = scratch.alloc<T>({B, nn::kRootTransformFeatures});
  nn::root_transform_features<T>(feat, tfm);
  View<T> tok = scratch.alloc<T>({B, d});
  nn::linear_forward<T>(tok, feat, w.init_tfm);
  nn::add_row_vector<T>(tok, w.init_tfm_type);
  // The token sits first in each row's constant memory (encode_condition's order).
  View<T> rows = scratch.alloc<T>({R, d});
  for (int64_t r = 0; r < R; ++r) {
    const T* src = tok.data + mem.rows.source[r] * d;
    std::memcpy(rows.data + r * d, src, sizeof(T) * d);
    std::memcpy(mem.tokens.data + r * mem.len * d, src, sizeof(T) * d);
  }
  View<T> kv = scratch.alloc<T>({R, 2 * d});
  for (size_t l = 0; l < mem.kv.size(); ++l) {
    nn::project_kv_forward<T>(kv, rows, w.layers[l].multihead_attn);
    for (int64_t r = 0; r < R; ++r)
      std::memcpy(mem.kv[l].data + r * mem.len * 2 * d, kv.data + r * 2 * d, sizeof(T) * 2 * d);
  }
}

template <class T>
CphoiSegmentModel<T>::CphoiSegmentModel(const nn::Cphoi<T>& net, nn::CphoiMemory<T>& mem, double guidance,
                                        nn::Arena& arena)
    : net_(net), mem_(mem), den_(net, mem, guidance), arena_(arena) {}

template <class T>
void CphoiSegmentModel<T>::set_root_transforms(CView<T> tfm) {
  diffusion::set_root_transforms(net_, mem_, tfm, arena_);
}

template <class T>
void CphoiSegmentModel<T>::denoise(View<T> x0, CView<T> x_t, CView<T> prefix, int64_t t) {
  den_.forward(x0, x_t, prefix, t, arena_, nullptr);
}

int64_t rollout_segments(int64_t n_frames, int64_t context_len, int64_t pred_len) {
  HOI_CHECK(context_len >= 1 && pred_len >= 1, "rollout: context_len and pred_len must be positive");
  HOI_CHECK(n_frames > context_len, "rollout: ", n_frames, " frames leave none to generate after the ",
            context_len, "-frame prefix");
  return (n_frames - context_len + pred_len - 1) / pred_len;
}

uint64_t noise_seed(uint64_t seed, int64_t segment, int64_t sample) {
  return nn::splitmix64(nn::splitmix64(seed ^ 0x6e6f697365ull) ^
                        nn::splitmix64(static_cast<uint64_t>(segment)) ^
                        nn::splitmix64(~static_cast<uint64_t>(sample)));
}

template <class T>
void segment_noise(View<T> z, const std::vector<uint64_t>& seeds, int64_t segment) {
  HOI_CHECK(z.shape.rank >= 1, "segment noise: z needs a batch dimension");
  const int64_t B = z.shape[0], n = z.numel() / std::max<int64_t>(B, 1);
  HOI_CHECK(static_cast<int64_t>(seeds.size()) == B, "segment noise: ", seeds.size(), " seeds for ", B, " samples");
  for (int64_t b = 0; b < B; ++b) {
    nn::Rng rng(noise_seed(seeds[b], segment, b));
    for (int64_t i = 0; i < n; ++i) z.data[b * n + i] = T(rng.normal());
  }
}

template <class T>
void segment_noise(View<T> z, uint64_t seed, int64_t segment) {
  segment_noise(z, std::vector<uint64_t>(z.shape.rank >= 1 ? size_t(z.shape[0]) : 0, seed), segment);
}

template <class T>
Rollout<T> rollout(SegmentModel<T>& model, const Schedule& schedule, const repr::Normalizer& normalizer,
                   CView<T> prefix, CView<T> decode_tfm, const RolloutOptions& options,
                   const SegmentSampler<T>& sampler) {
  const int64_t B = model.batch(), C = model.context_len(), P = model.pred_len(), F = model.features();
  HOI_CHECK(F == repr::kFeatureDim, "rollout: the model has ", F, " features, the representation ",
            repr::kFeatureDim);
  nn::check_shape(prefix.shape, nn::Shape{B, C, F}, "rollout prefix");
  nn::check_shape(decode_tfm.shape, nn::Shape{B, 4, 4}, "rollout decode transforms");
  const int64_t segments = rollout_segments(options.n_frames, C, P);
  const int64_t capacity = C + segments * P;

  // Each sample's buffer [capacity, F], normalised; `len` frames filled.
  std::vector<T> buf(B * capacity * F), raw(capacity * F), tfms(B * 16), window(B * C * F), z(B * P * F),
      x0(B * P * F);
  for (int64_t b = 0; b < B; ++b) std::copy_n(prefix.data + b * C * F, C * F, buf.begin() + b * capacity * F);
  Rollout<T> out;
  out.batch = B;
  out.frames = options.n_frames;
  out.segments = segments;
  out.root_tfms.resize(B * segments * 16);
  int64_t len = C;
  for (int64_t k = 0; k < segments; ++k) {
    for (int64_t b = 0; b < B; ++b) {
      const T* sample = buf.data() + b * capacity * F;
      normalizer.denormalize<T>(View<T>(raw.data(), {len, F}), CView<T>(sample, {len, F}));
      repr::root_transform<T>(View<T>(tfms.data() + b * 16, {4, 4}), CView<T>(raw.data(), {len, F}),
                              CView<T>(decode_tfm.data + b * 16, {4, 4}), len - C);
      std::copy_n(tfms.data() + b * 16, 16, out.root_tfms.begin() + (b * segments + k) * 16);
      std::copy_n(sample + (len - C) * F, C * F, window.begin() + b * C * F);
    }
    model.set_root_transforms(CView<T>(tfms.data(), {B, 4, 4}));
    if (options.sample_seeds.empty())
      segment_noise<T>(View<T>(z.data(), {B, P, F}), options.seed, k);
    else
      segment_noise<T>(View<T>(z.data(), {B, P, F}), options.sample_seeds, k);
    const CView<T> win(window.data(), {B, C, F});
    const View<T> x0v(x0.data(), {B, P, F});
    if (sampler) {
      sampler(x0v, {k, len, CView<T>(z.data(), {B, P, F}), win, CView<T>(buf.data(), {B, capacity, F})});
    } else {
      const Denoise<T> denoise = [&](View<T> x, CView<T> x_t, int64_t t) { model.denoise(x, x_t, win, t); };
      ddim_sample<T>(x0v, CView<T>(z.data(), {B, P, F}), schedule, denoise, options.hooks, k);
    }
    for (int64_t b = 0; b < B; ++b)
      std::copy_n(x0.begin() + b * P * F, P * F, buf.begin() + (b * capacity + len) * F);
    len += P;
  }
  out.features.resize(B * options.n_frames * F);
  for (int64_t b = 0; b < B; ++b)
    std::copy_n(buf.begin() + b * capacity * F, options.n_frames * F,
                out.features.begin() + b * options.n_frames * F);
  return out;
}

#define HOI_INSTANTIATE(T)                                                                                \
  template Denoise<T> guided_denoise<T>(const nn::GuidedDenoiser<T>&, CView<T>, nn::Arena&);              \
  template void ddim_sample<T>(View<T>, CView<T>, const Schedule&, const Denoise<T>&, const SampleHooks&, \
                               int64_t);                                                                  \
  template void set_root_transforms<T>(const nn::Cphoi<T>&, nn::CphoiMemory<T>&, CView<T>, nn::Arena&);   \
  template class CphoiSegmentModel<T>;                                                                    \
  template void segment_noise<T>(View<T>, uint64_t, int64_t);                                             \
  template void segment_noise<T>(View<T>, const std::vector<uint64_t>&, int64_t);                          \
  template Rollout<T> rollout<T>(SegmentModel<T>&, const Schedule&, const repr::Normalizer&, CView<T>,    \
                                 CView<T>, const RolloutOptions&, const SegmentSampler<T>&);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::diffusion
