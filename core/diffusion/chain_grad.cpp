#include "diffusion/chain_grad.h"

#include <algorithm>

namespace hoidini::diffusion {

template <class T>
DdimChain<T>::DdimChain(const nn::GuidedDenoiser<T>& den, CView<T> prefix, const Schedule& schedule,
                        ChainActivations mode, nn::Arena& arena)
    : den_(den), prefix_(prefix), schedule_(schedule), steps_(ddim_steps(schedule)), mode_(mode), arena_(arena) {}

template <class T>
DdimChain<T>::~DdimChain() {
  release();
}

template <class T>
void DdimChain<T>::release() {
  tapes_.clear();
  if (holding_) arena_.reset(base_);
  holding_ = false;
}

template <class T>
void DdimChain<T>::forward(View<T> out, CView<T> z, const SampleHooks& hooks, int64_t segment) {
  release();
  base_ = arena_.mark();
  holding_ = true;
  inputs_.clear();
  const bool store = mode_ == ChainActivations::Store;
  if (store) tapes_.resize(steps_.size());
  // ddim_sample itself runs the chain, so the result is its result; the denoiser calls only
  // remember their inputs (and, stored, their tapes, which stay in the arena below the next call).
  const Denoise<T> record = [&](View<T> x0, CView<T> x_t, int64_t t) {
    const size_t k = inputs_.size();
    inputs_.emplace_back(x_t.begin(), x_t.end());
    den_.forward(x0, x_t, prefix_, t, arena_, store ? &tapes_[k] : nullptr);
  };
  ddim_sample<T>(out, z, schedule_, record, hooks, segment);
}

template <class T>
void DdimChain<T>::backward(View<T> d_z, CView<T> d_out) {
  HOI_CHECK(inputs_.size() == steps_.size(), "DDIM chain backward: no forward to differentiate");
  nn::check_shape(d_out.shape, d_z.shape, "DDIM chain backward");
  const nn::Shape shape = d_z.shape;
  const int64_t n = shape.numel();
  std::vector<T> g(d_out.begin(), d_out.end()), d_x0(n), d_in(n), x0(n);
  for (size_t k = steps_.size(); k-- > 0;) {
    const T a = T(steps_[k].a), b = T(steps_[k].b);
    for (int64_t i = 0; i < n; ++i) d_x0[i] = b * g[i];
    const CView<T> x_k(inputs_[k].data(), shape);
    const View<T> d_in_v(d_in.data(), shape);
    if (mode_ == ChainActivations::Store) {
      den_.backward(d_in_v, CView<T>(d_x0.data(), shape), tapes_[k], arena_);
    } else {
      nn::ArenaScope scope(arena_);
      nn::CphoiTape<T> tape;
      den_.forward(View<T>(x0.data(), shape), x_k, prefix_, steps_[k].t, arena_, &tape);
      den_.backward(d_in_v, CView<T>(d_x0.data(), shape), tape, arena_);
    }
    for (int64_t i = 0; i < n; ++i) g[i] = a * g[i] + d_in[i];
  }
  std::copy(g.begin(), g.end(), d_z.begin());
}

template class DdimChain<float>;
template class DdimChain<double>;

}  // namespace hoidini::diffusion
