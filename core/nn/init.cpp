#include "nn/init.h"

#include <cmath>
#include <string>

#include "nn/rng.h"

namespace hoidini::nn {

namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The weight that sits beside a bias ("a.b.bias" -> "a.b.weight"), if any.
const ParamInfo* sibling_weight(const ParamLayout& layout, const std::string& bias_name) {
  return layout.find(bias_name.substr(0, bias_name.size() - 4) + "weight");
}

}  // namespace

template <class T>
void init_default(ParamStore<T>& params, uint64_t seed) {
  Rng rng(seed);
  const ParamLayout& layout = params.layout();
  for (size_t i = 0; i < layout.entries().size(); ++i) {
    const ParamInfo& e = layout.entries()[i];
    View<T> v = params.at(i);
    auto uniform = [&](double bound) {
      for (auto& x : v) x = T(rng.uniform(-bound, bound));
    };
    auto fill = [&](double value) {
      for (auto& x : v) x = T(value);
    };
    const std::string& n = e.name;
    if (ends_with(n, "running_mean")) {
      fill(0);
    } else if (ends_with(n, "running_var")) {
      fill(1);
    } else if (ends_with(n, "_type_embedding")) {
      for (auto& x : v) x = T(0.1 * rng.normal());
    } else if (ends_with(n, "embeddings.weight")) {
      for (auto& x : v) x = T(rng.normal());
    } else if (ends_with(n, "in_proj_weight")) {
      uniform(std::sqrt(6.0 / static_cast<double>(e.shape[0] + e.shape[1])));
    } else if (ends_with(n, "in_proj_bias") || ends_with(n, "out_proj.bias")) {
      fill(0);
    } else if (ends_with(n, "weight") && e.shape.rank == 2) {
      uniform(1.0 / std::sqrt(static_cast<double>(e.shape[1])));
    } else if (ends_with(n, "weight")) {  // LayerNorm / BatchNorm scale
      fill(1);
    } else if (ends_with(n, "bias")) {
      const ParamInfo* w = sibling_weight(layout, n);
      if (w && w->shape.rank == 2)
        uniform(1.0 / std::sqrt(static_cast<double>(w->shape[1])));
      else
        fill(0);
    } else {
      HOI_FAIL("init: no rule for parameter '", n, "'");
    }
  }
}

template void init_default<float>(ParamStore<float>&, uint64_t);
template void init_default<double>(ParamStore<double>&, uint64_t);

}  // namespace hoidini::nn
