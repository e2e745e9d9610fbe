// Reverse mode through one segment's DDIM chain (sampler.h): the gradient of a loss on the chain's
// output with respect to its noise z, what DNO optimises (spec 9). The chain is
//   x_{k+1} = a_k x_k + b_k D(x_k, t_k),   out = x_K   (x_0 = z, the last step has a = 0, b = 1),
// so with g = dL/dx_{k+1}:   dL/dx_k = a_k g + J_D(x_k)^T (b_k g),   and dL/dz = dL/dx_0.
// The weights, the memory and the prefix are constants (the prefix is the previous segment's
// output, fixed while this segment is optimised).
//
// Two activation modes with identical gradients:
//   Store      every step's tape stays in the arena from forward to backward (T tapes alive);
//   Recompute  only each step's input x_k is kept, and backward reruns that step's forward with a
//              tape (one tape alive at a time, T more forwards).
#pragma once

#include <cstdint>
#include <vector>

#include "diffusion/sampler.h"

namespace hoidini::diffusion {

enum class ChainActivations { Store, Recompute };

template <class T>
class DdimChain {
 public:
  // den, prefix [B, C, F], schedule and arena outlive the chain. The arena holds the stored tapes
  // (Store) between forward and backward and every step's scratch.
  DdimChain(const nn::GuidedDenoiser<T>& den, CView<T> prefix, const Schedule& schedule,
            ChainActivations mode, nn::Arena& arena);
  ~DdimChain();
  DdimChain(const DdimChain&) = delete;
  DdimChain& operator=(const DdimChain&) = delete;

  // out [B, P, F] from z [B, P, F]: ddim_sample's result bit for bit, keeping what backward needs
  // until the next forward.
  void forward(View<T> out, CView<T> z, const SampleHooks& hooks = {}, int64_t segment = 0);
  // d_z [B, P, F] from d_out [B, P, F], the gradient of the loss at the last forward's output.
  void backward(View<T> d_z, CView<T> d_out);

 private:
  void release();

  const nn::GuidedDenoiser<T>& den_;
  CView<T> prefix_;
  const Schedule& schedule_;
  std::vector<DdimStep> steps_;
  ChainActivations mode_;
  nn::Arena& arena_;
  nn::Arena::Mark base_{};
  bool holding_ = false;                // arena_ holds this chain's tapes above base_
  std::vector<std::vector<T>> inputs_;  // x_k of every step of the last forward
  std::vector<nn::CphoiTape<T>> tapes_;  // Store: the tape of every step
};

}  // namespace hoidini::diffusion
