// Shapes and non-owning, contiguous, row-major tensor views.
//
// Memory is owned by an Arena or a ParamStore; a View is a pointer plus a shape and is passed by
// value. There are no strides: head slices and row blocks are handled inside kernels.
#pragma once

#include <array>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <type_traits>

#include "nn/check.h"

namespace hoidini::nn {

struct Shape {
  static constexpr int kMaxRank = 4;
  std::array<int64_t, kMaxRank> dims{};
  int rank = 0;

  Shape() = default;
  Shape(std::initializer_list<int64_t> d) {
    HOI_CHECK(d.size() <= kMaxRank, "tensor rank ", d.size(), " exceeds ", kMaxRank);
    for (int64_t v : d) dims[rank++] = v;
  }
  int64_t numel() const {
    int64_t n = 1;
    for (int i = 0; i < rank; ++i) n *= dims[i];
    return n;
  }
  // Negative indices count from the back, as in PyTorch.
  int64_t operator[](int i) const { return dims[i < 0 ? rank + i : i]; }
  int64_t cols() const { return rank == 0 ? 1 : dims[rank - 1]; }
  int64_t rows() const { return cols() == 0 ? 0 : numel() / cols(); }
  bool operator==(const Shape& o) const {
    if (rank != o.rank) return false;
    for (int i = 0; i < rank; ++i)
      if (dims[i] != o.dims[i]) return false;
    return true;
  }
  std::string str() const {
    std::string s = "[";
    for (int i = 0; i < rank; ++i) s += (i ? ", " : "") + std::to_string(dims[i]);
    return s + "]";
  }
};

template <class T>
struct View {
  T* data = nullptr;
  Shape shape;

  View() = default;
  View(T* d, Shape s) : data(d), shape(s) {}
  // A mutable view converts to a read-only one.
  template <class U = T, class = std::enable_if_t<!std::is_const_v<U>>>
  operator View<const U>() const {
    return {data, shape};
  }

  bool empty() const { return data == nullptr; }
  int64_t numel() const { return shape.numel(); }
  int64_t rows() const { return shape.rows(); }
  int64_t cols() const { return shape.cols(); }
  T& operator[](int64_t i) const { return data[i]; }
  T* begin() const { return data; }
  T* end() const { return data + numel(); }

  // The i-th sub-tensor along the first dimension: [B, T, C].slice(b) is [T, C].
  View slice(int64_t i) const {
    Shape s;
    for (int d = 1; d < shape.rank; ++d) s.dims[s.rank++] = shape.dims[d];
    return {data + i * s.numel(), s};
  }
  // Rows [r0, r0 + n) when the view is read as a matrix of rows() x cols().
  View row_block(int64_t r0, int64_t n) const { return {data + r0 * cols(), Shape{n, cols()}}; }
  View reshape(Shape s) const {
    HOI_CHECK(s.numel() == numel(), "cannot reshape ", shape.str(), " to ", s.str());
    return {data, s};
  }
};

template <class T>
using CView = View<const T>;

// Shape equality check with a message that names the tensor.
inline void check_shape(const Shape& got, const Shape& want, const char* what) {
  HOI_CHECK(got == want, what, ": shape ", got.str(), ", expected ", want.str());
}

}  // namespace hoidini::nn
