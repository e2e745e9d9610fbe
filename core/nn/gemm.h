// The only entry point to matrix multiplication (Eigen's GEMM behind it).
//
// BLAS semantics on row-major matrices with a leading dimension, so head slices of a packed
// [rows, 3*d] QKV buffer are passed without copies:  C = alpha * op(A) * op(B) + beta * C.
// Called outside an OpenMP parallel region, Eigen threads the product; inside one it runs serially.
#pragma once

#include <cstdint>

#include "nn/tensor.h"

namespace hoidini::nn {

template <class T>
struct MatRef {
  T* data;
  int64_t rows, cols, ld;  // ld = distance in elements between consecutive rows
};

// The whole of a view read as a rows() x cols() matrix.
template <class T>
MatRef<T> mat(View<T> v) {
  return {v.data, v.rows(), v.cols(), v.cols()};
}
template <class T>
MatRef<const T> cmat(View<T> v) {
  return {v.data, v.rows(), v.cols(), v.cols()};
}

enum class Op { N, T };

template <class T>
void gemm(Op op_a, Op op_b, T alpha, MatRef<const T> a, MatRef<const T> b, T beta, MatRef<T> c);

// Column sums of a rows x cols matrix added into out[cols] (bias gradients).
template <class T>
void add_column_sums(T* out, MatRef<const T> a);

}  // namespace hoidini::nn
