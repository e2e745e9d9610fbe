// An owned tensor for the tests: a std::vector with a shape, viewed as the engine's views.
#pragma once

#include <limits>
#include <vector>

#include "nn/rng.h"
#include "nn/tensor.h"
#include "support/gradcheck.h"

namespace hoidini::test {

struct Buf {
  std::vector<double> data;
  nn::Shape shape;
  explicit Buf(nn::Shape s, double fill = 0.0) : data(static_cast<size_t>(s.numel()), fill), shape(s) {}
  nn::View<double> view() { return {data.data(), shape}; }
  nn::CView<double> cview() const { return {data.data(), shape}; }
};

inline Buf randn(nn::Shape s, nn::Rng& rng, double scale = 1.0) {
  Buf b(s);
  fill_normal(b.view(), rng, scale);
  return b;
}
// NaN-filled: a backward that reads its output gradient buffer before writing it shows up.
inline Buf nan_buf(nn::Shape s) {
  return Buf(s, std::numeric_limits<double>::quiet_NaN());
}

}  // namespace hoidini::test
