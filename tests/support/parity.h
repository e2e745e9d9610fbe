// Helpers of the PyTorch parity tests: load a twin's parameters into our stores, read its inputs,
// and compare our tensors with its outputs and gradients (max|ours - torch| / max|torch|, NMSE).
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "nn/param_store.h"
#include "nn/safetensors.h"
#include "support/compare.h"

namespace hoidini::test {

// A tensor of the twin's file with its shape, as a float buffer we own.
struct Tensor {
  std::vector<float> data;
  nn::Shape shape;
  nn::View<float> view() { return {data.data(), shape}; }
  nn::CView<float> cview() const { return {data.data(), shape}; }
};
Tensor read_tensor(const nn::SafeTensorsFile& f, const std::string& name);
std::vector<int64_t> read_ints(const nn::SafeTensorsFile& f, const std::string& name);
std::vector<uint8_t> read_mask(const nn::SafeTensorsFile& f, const std::string& name);
Tensor zeros_like(const Tensor& t);

// Parameters stored under "param.<state_dict key>" into a store of the given layout.
nn::ParamStore<float> load_twin_params(const nn::SafeTensorsFile& f, const nn::ParamLayout& layout);

// EXPECT that ours matches the twin's tensor `name`; prints the metrics either way.
void expect_match(const nn::SafeTensorsFile& f, const std::string& name, const float* ours, int64_t n,
                  double tol);
inline void expect_match(const nn::SafeTensorsFile& f, const std::string& name, nn::CView<float> ours,
                         double tol) {
  expect_match(f, name, ours.data, ours.numel(), tol);
}
// Every trainable parameter's gradient against "grad.<name>".
void expect_param_grads_match(const nn::SafeTensorsFile& f, const nn::GradStore<float>& grads, double tol);

}  // namespace hoidini::test

namespace hoidini::test {

// The layout a bind function declares.
template <class Bind>
nn::ParamLayout layout_of(Bind bind) {
  nn::ParamLayout layout;
  bind(nn::Binder<float>(&layout));
  return layout;
}

// A module bound to the twin's parameters, with a zeroed gradient store of the same layout.
template <class Bind>
struct TwinModule {
  using W = decltype(std::declval<Bind>()(nn::Binder<float>(static_cast<nn::ParamLayout*>(nullptr))));
  nn::ParamStore<float> params;
  nn::GradStore<float> grads;
  W w, dw;
  TwinModule(const nn::SafeTensorsFile& f, Bind bind)
      : params(load_twin_params(f, layout_of(bind))),
        grads(params.layout()),
        w(bind(nn::Binder<float>(&params))),
        dw(bind(nn::Binder<float>(&grads))) {}
};

}  // namespace hoidini::test
