#include "nn/optim.h"

#include <cmath>
#include <cstring>

namespace hoidini::nn {

namespace {

// Below this many elements a parallel region costs more than the update.
constexpr int64_t kParallelMin = 32768;

std::vector<std::pair<int64_t, int64_t>> trainable_ranges(const ParamLayout& layout) {
  std::vector<std::pair<int64_t, int64_t>> r;
  for (const auto& e : layout.entries())
    if (e.trainable) r.emplace_back(e.offset, e.offset + e.shape.numel());
  return r;
}

}  // namespace

template <class T>
AdamW<T>::AdamW(const ParamLayout& layout, const AdamWConfig& config)
    : config_(config), m_(layout), v_(layout), ranges_(trainable_ranges(layout)) {
  HOI_CHECK(config.lr >= 0 && config.eps >= 0 && config.weight_decay >= 0, "AdamW: lr ", config.lr, ", eps ",
            config.eps, " and weight_decay ", config.weight_decay, " must be non-negative");
  HOI_CHECK(config.beta1 >= 0 && config.beta1 < 1 && config.beta2 >= 0 && config.beta2 < 1, "AdamW: betas (",
            config.beta1, ", ", config.beta2, ") must be in [0, 1)");
}

template <class T>
void AdamW<T>::step(ParamStore<T>& params, const GradStore<T>& grads) {
  HOI_CHECK(params.layout() == m_.layout() && grads.layout() == m_.layout(),
            "AdamW: parameter or gradient layout differs from the optimiser's");
  ++step_;
  const AdamWConfig& c = config_;
  const double t = static_cast<double>(step_);
  // Scalars rounded to T as PyTorch rounds Python floats to the tensor's dtype.
  const T decay = T(1.0 - c.lr * c.weight_decay);
  const T b1 = T(c.beta1), one_b1 = T(1.0 - c.beta1);
  const T b2 = T(c.beta2), one_b2 = T(1.0 - c.beta2);
  const T step_size = T(c.lr / (1.0 - std::pow(c.beta1, t)));
  const T bc2_sqrt = T(std::sqrt(1.0 - std::pow(c.beta2, t)));
  const T eps = T(c.eps);
  T* p = params.data();
  const T* g = grads.data();
  T* m = m_.data();
  T* v = v_.data();
#pragma omp parallel if (m_.layout().trainable_size() > kParallelMin)
  for (const auto& r : ranges_) {
#pragma omp for schedule(static) nowait
    for (int64_t i = r.first; i < r.second; ++i) {
      p[i] *= decay;
      m[i] = m[i] * b1 + one_b1 * g[i];
      v[i] = v[i] * b2 + one_b2 * g[i] * g[i];
      const T denom = std::sqrt(v[i]) / bc2_sqrt + eps;
      p[i] = p[i] + (-step_size) * m[i] / denom;
    }
  }
}

template <class T>
void AdamW<T>::save_state(SafeTensorsWriter& w, const std::string& prefix) const {
  const auto& entries = m_.layout().entries();
  for (size_t i = 0; i < entries.size(); ++i) {
    if (!entries[i].trainable) continue;
    w.add<T>(prefix + "m." + entries[i].name, m_.at(i));
    w.add<T>(prefix + "v." + entries[i].name, v_.at(i));
  }
  const int64_t s = step_;
  w.add<int64_t>(prefix + "step", CView<int64_t>(&s, Shape{}));
}

template <class T>
void AdamW<T>::load_state(const SafeTensorsFile& f, const std::string& prefix) {
  const std::string step_name = prefix + "step";
  const TensorRecord& sr = f.get(step_name);
  HOI_CHECK(sr.numel() == 1, f.origin(), ": '", step_name, "' must hold one value");
  const int64_t s = f.values<int64_t>(step_name)[0];
  HOI_CHECK(s >= 0, f.origin(), ": '", step_name, "' is negative (", s, ")");

  // Filled aside and committed at the end, so a failed load leaves the optimiser as it was.
  ParamStore<T> m(m_.layout()), v(v_.layout());
  const ParamLayout& layout = m_.layout();
  for (size_t i = 0; i < layout.entries().size(); ++i) {
    if (!layout.entries()[i].trainable) continue;
    f.copy_to<T>(prefix + "m." + layout.entries()[i].name, m.at(i));
    f.copy_to<T>(prefix + "v." + layout.entries()[i].name, v.at(i));
  }
  for (const auto& r : f.tensors())
    for (const char* part : {"m.", "v."}) {
      const std::string p = prefix + part;
      if (r.name.rfind(p, 0) != 0) continue;
      const ParamInfo* e = layout.find(r.name.substr(p.size()));
      HOI_CHECK(e && e->trainable, f.origin(), ": optimiser state '", r.name,
                "' names no trainable parameter of the model");
    }
  // Copied into the existing buffers so that pointers to the state stay valid.
  std::memcpy(m_.data(), m.data(), sizeof(T) * static_cast<size_t>(m_.size()));
  std::memcpy(v_.data(), v.data(), sizeof(T) * static_cast<size_t>(v_.size()));
  step_ = s;
}

template <class T>
Ema<T>::Ema(const ParamStore<T>& params, double beta) : beta_(beta), ema_(params) {
  HOI_CHECK(beta >= 0 && beta <= 1, "EMA: beta ", beta, " must be in [0, 1]");
}

template <class T>
void Ema<T>::update(const ParamStore<T>& params) {
  HOI_CHECK(params.layout() == ema_.layout(), "EMA: parameter layout differs from the average's");
  const T b = T(beta_), one_b = T(1.0 - beta_);
  const auto& entries = ema_.layout().entries();
  const T* p = params.data();
  T* e = ema_.data();
#pragma omp parallel if (ema_.size() > kParallelMin)
  for (const auto& info : entries) {
    const int64_t begin = info.offset, end = info.offset + info.shape.numel();
    if (!info.trainable) {
#pragma omp single nowait
      std::memcpy(e + begin, p + begin, sizeof(T) * static_cast<size_t>(end - begin));
      continue;
    }
#pragma omp for schedule(static) nowait
    for (int64_t i = begin; i < end; ++i) e[i] = b * e[i] + one_b * p[i];
  }
}

template class AdamW<float>;
template class AdamW<double>;
template class Ema<float>;
template class Ema<double>;

}  // namespace hoidini::nn
