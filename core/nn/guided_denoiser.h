// Classifier-free guidance on the x0 prediction (spec 5.9):
//   x0 = x0_uncond + s * (x0_cond - x0_uncond),
// with the conditional and unconditional passes run as one batch of 2B rows on a memory built with
// MemoryRows::guided(B). With s = 1 the unconditional pass is skipped (memory of MemoryRows::plain).
// Backward is to x_t only: the weights are frozen (DNO, sampling).
#pragma once

#include "nn/cphoi.h"

namespace hoidini::nn {

template <class T>
class GuidedDenoiser {
 public:
  GuidedDenoiser(const Cphoi<T>& net, const CphoiMemory<T>& mem, double scale);

  int64_t batch() const { return batch_; }
  double scale() const { return scale_; }
  bool guided() const { return guided_; }

  // x_t [B, pred_len, F], prefix [B, context_len, F], one timestep for the batch -> x0 [B, pred_len, F].
  void forward(View<T> x0, CView<T> x_t, CView<T> prefix, int64_t t, Arena& arena, CphoiTape<T>* tape) const;
  void backward(View<T> d_xt, CView<T> d_x0, const CphoiTape<T>& tape, Arena& scratch) const;

 private:
  const Cphoi<T>& net_;
  const CphoiMemory<T>& mem_;
  double scale_;
  bool guided_;
  int64_t batch_;
};

}  // namespace hoidini::nn
