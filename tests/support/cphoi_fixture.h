// A tiny CPHOI network with a random condition, for the gradient and unit tests of the denoiser.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "nn/arena.h"
#include "nn/cphoi.h"
#include "nn/rng.h"

namespace hoidini::test {

// d=16, 2 layers, 2 heads, 13 features, 3 + 4 frames, 24 points, narrow PointNet++, compact text.
nn::CphoiConfig tiny_cphoi_config();

template <class T>
struct CphoiFixture {
  nn::CphoiConfig cfg;
  nn::ParamStore<T> params;
  nn::GradStore<T> grads;
  std::unique_ptr<nn::Cphoi<T>> net;
  int64_t batch;
  std::vector<T> points, normals, tfm, x_t, prefix;
  std::vector<std::string> prompts;
  nn::PointNetGraph graph;

  CphoiFixture(int64_t batch, uint64_t seed, nn::CphoiConfig config = tiny_cphoi_config());
  // Encodes the prompts with the network's text encoder into `arena` and returns the condition.
  nn::CphoiCondition<T> condition(nn::Arena& arena, const nn::RunMode& mode, bool record);
  nn::CView<T> x_t_view() const;
  nn::CView<T> prefix_view() const;
};

}  // namespace hoidini::test
