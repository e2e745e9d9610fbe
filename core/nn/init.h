// PyTorch's default initialisation, applied to a parameter store by parameter name, so a fresh
// model (training from scratch, tests, benchmarks) starts where the reference's would.
//   2-D weights: U(+-1/sqrt(fan_in)) (nn.Linear's kaiming_uniform(a=sqrt(5)));
//   Linear biases: U(+-1/sqrt(fan_in)); attention in_proj_weight: xavier_uniform; in_proj_bias and
//   out_proj.bias: 0; 1-D norm weights 1, their biases 0; running_mean 0, running_var 1;
//   embedding tables N(0, 1); *_type_embedding 0.1 * N(0, 1) (spec 5.3).
#pragma once

#include <cstdint>

#include "nn/param_store.h"

namespace hoidini::nn {

template <class T>
void init_default(ParamStore<T>& params, uint64_t seed);

}  // namespace hoidini::nn
