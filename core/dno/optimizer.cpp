#include "dno/optimizer.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "diffusion/sampler.h"
#include "dno/decorrelation.h"
#include "nn/optim.h"
#include "nn/param_store.h"
#include "nn/rng.h"

namespace hoidini::dno {

namespace {

enum Stream : uint64_t { kPerturb = 1, kPadding };

uint64_t stream(uint64_t seed, Stream s, int64_t step, int64_t sample) {
  return nn::splitmix64(nn::splitmix64(seed ^ (0x646e6f00ull + s)) ^ nn::splitmix64(static_cast<uint64_t>(step)) ^
                        nn::splitmix64(~static_cast<uint64_t>(sample)));
}

}  // namespace

void DnoOptions::validate() const {
  HOI_CHECK(steps >= 1, "DNO: steps must be at least 1, got ", steps);
  HOI_CHECK(lr > 0 && std::isfinite(lr), "DNO: lr must be positive, got ", lr);
  HOI_CHECK(warmup >= 0, "DNO: warmup must not be negative, got ", warmup);
  HOI_CHECK(perturb_scale >= 0 && diff_penalty >= 0 && decorrelate >= 0,
            "DNO: perturb_scale, diff_penalty and decorrelate must not be negative");
}

double lr_factor(int64_t step, int64_t steps, int64_t warmup) {
  const double warm = step < warmup ? static_cast<double>(step) / static_cast<double>(warmup) : 1.0;
  const double cosine = (std::cos(std::numbers::pi * static_cast<double>(step) / static_cast<double>(steps)) + 1) / 2;
  return warm * cosine;
}

template <class T>
double regularizers(CView<T> z, CView<T> z0, const DnoOptions& opt, nn::Rng& pad, View<T> grad, double& diff,
                    double& decor) {
  nn::check_shape(z0.shape, z.shape, "DNO regularisers z0");
  nn::check_shape(grad.shape, z.shape, "DNO regularisers gradient");
  const int64_t n = z.numel();
  double norm = 0;
  for (int64_t k = 0; k < n; ++k) norm += double(z.data[k] - z0.data[k]) * double(z.data[k] - z0.data[k]);
  diff = std::sqrt(norm);
  // ||z - z0|| has no gradient at z0 (the first step); its subgradient 0 is taken there.
  if (diff > 0 && opt.diff_penalty > 0)
    for (int64_t k = 0; k < n; ++k)
      grad.data[k] += static_cast<T>(opt.diff_penalty * double(z.data[k] - z0.data[k]) / diff);
  decor = opt.decorrelate > 0 ? decorrelation<T>(z, pad, grad, opt.decorrelate) : 0.0;
  return opt.diff_penalty * diff + opt.decorrelate * decor;
}

template <class T>
DnoResult<T> optimize(CView<T> z0, const Task<T>& task, const DnoOptions& opt, const DnoHooks& hooks) {
  opt.validate();
  HOI_CHECK(z0.shape.rank == 3, "DNO: z must be [B, P, F], got ", z0.shape.str());
  const int64_t B = z0.shape[0], P = z0.shape[1], F = z0.shape[2], per = P * F;
  nn::ParamLayout layout;
  layout.add("z", z0.shape);
  nn::ParamStore<T> z(layout);
  nn::GradStore<T> grad(layout);
  std::copy(z0.begin(), z0.end(), z.data());
  nn::AdamW<T> adam(layout, {opt.lr, 0.9, 0.999, 1e-8, 0.0});

  DnoResult<T> result;
  DnoStep report;
  report.steps = opt.steps;
  std::vector<double> losses;
  for (int64_t i = 0; i < opt.steps; ++i) {
    if (hooks.cancelled && hooks.cancelled()) throw diffusion::Cancelled("DNO cancelled");
    const double f = lr_factor(i, opt.steps, opt.warmup);
    adam.set_lr(opt.lr * f);
    const CView<T> zv(z.data(), z0.shape);
    const View<T> gv(grad.data(), z0.shape);
    losses.clear();
    task(zv, losses, gv);
    HOI_CHECK(static_cast<int64_t>(losses.size()) == B, "DNO: the task returned ", losses.size(),
              " losses for ", B, " samples");
    report.task = losses;
    report.diff.assign(B, 0.0);
    report.decorrelation.assign(B, 0.0);
    for (int64_t b = 0; b < B; ++b) {
      nn::Rng pad(stream(opt.seed, kPadding, i, b));
      regularizers<T>(CView<T>(z.data() + b * per, {P, F}), CView<T>(z0.data + b * per, {P, F}), opt, pad,
                      View<T>(grad.data() + b * per, {P, F}), report.diff[b], report.decorrelation[b]);
    }
    result.last_task = losses;
    const bool stop =
        opt.loss_stop && std::all_of(losses.begin(), losses.end(), [&](double l) { return l <= *opt.loss_stop; });
    if (!stop) {
      for (int64_t b = 0; b < B; ++b) {
        T* g = grad.data() + b * per;
        double n = 0;
        for (int64_t k = 0; k < per; ++k) n += double(g[k]) * double(g[k]);
        n = std::sqrt(n);
        if (n > 0)
          for (int64_t k = 0; k < per; ++k) g[k] = static_cast<T>(double(g[k]) / n);
      }
      adam.step(z, grad);
      if (opt.perturb_scale > 0)
        for (int64_t b = 0; b < B; ++b) {
          nn::Rng rng(stream(opt.seed, kPerturb, i, b));
          T* zb = z.data() + b * per;
          for (int64_t k = 0; k < per; ++k) zb[k] += static_cast<T>(opt.perturb_scale * f * rng.normal());
        }
      result.steps_run = i + 1;
    }
    report.step = i + 1;
    report.lr = opt.lr * f;
    if (hooks.progress) hooks.progress(report);
    if (stop) break;
  }
  result.z.assign(z.data(), z.data() + z.size());
  return result;
}

template double regularizers<float>(CView<float>, CView<float>, const DnoOptions&, nn::Rng&, View<float>, double&,
                                    double&);
template double regularizers<double>(CView<double>, CView<double>, const DnoOptions&, nn::Rng&, View<double>,
                                     double&, double&);
template DnoResult<float> optimize<float>(CView<float>, const Task<float>&, const DnoOptions&, const DnoHooks&);
template DnoResult<double> optimize<double>(CView<double>, const Task<double>&, const DnoOptions&, const DnoHooks&);

}  // namespace hoidini::dno
