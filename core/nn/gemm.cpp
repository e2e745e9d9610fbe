#include "nn/gemm.h"

#include <Eigen/Core>

namespace hoidini::nn {

namespace {
template <class T>
using RowMat = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
template <class T>
using MapC = Eigen::Map<const RowMat<T>, Eigen::Unaligned, Eigen::OuterStride<>>;
template <class T>
using Map = Eigen::Map<RowMat<T>, Eigen::Unaligned, Eigen::OuterStride<>>;

template <class T>
MapC<T> map(MatRef<const T> m) {
  return MapC<T>(m.data, m.rows, m.cols, Eigen::OuterStride<>(m.ld));
}

template <class T, class A, class B>
void assign(Map<T>& c, T alpha, const A& a, const B& b, T beta) {
  if (beta == T(0)) {
    if (alpha == T(1))
      c.noalias() = a * b;
    else
      c.noalias() = alpha * (a * b);
  } else {
    if (beta != T(1)) c *= beta;
    if (alpha == T(1))
      c.noalias() += a * b;
    else
      c.noalias() += alpha * (a * b);
  }
}
}  // namespace

template <class T>
void gemm(Op op_a, Op op_b, T alpha, MatRef<const T> a, MatRef<const T> b, T beta, MatRef<T> c) {
  const int64_t m = op_a == Op::N ? a.rows : a.cols;
  const int64_t k = op_a == Op::N ? a.cols : a.rows;
  const int64_t kb = op_b == Op::N ? b.rows : b.cols;
  const int64_t n = op_b == Op::N ? b.cols : b.rows;
  HOI_CHECK(k == kb && c.rows == m && c.cols == n, "gemm: shapes do not match (", m, "x", k, " * ", kb, "x",
            n, " -> ", c.rows, "x", c.cols, ")");
  if (m == 0 || n == 0) return;
  Map<T> cm(c.data, c.rows, c.cols, Eigen::OuterStride<>(c.ld));
  if (k == 0) {
    if (beta == T(0))
      cm.setZero();
    else
      cm *= beta;
    return;
  }
  const auto am = map(a);
  const auto bm = map(b);
  if (op_a == Op::N && op_b == Op::N) assign(cm, alpha, am, bm, beta);
  if (op_a == Op::N && op_b == Op::T) assign(cm, alpha, am, bm.transpose(), beta);
  if (op_a == Op::T && op_b == Op::N) assign(cm, alpha, am.transpose(), bm, beta);
  if (op_a == Op::T && op_b == Op::T) assign(cm, alpha, am.transpose(), bm.transpose(), beta);
}

template <class T>
void add_column_sums(T* out, MatRef<const T> a) {
  Eigen::Map<Eigen::Matrix<T, 1, Eigen::Dynamic>> o(out, a.cols);
  o += map(a).colwise().sum();
}

template void gemm<float>(Op, Op, float, MatRef<const float>, MatRef<const float>, float, MatRef<float>);
template void gemm<double>(Op, Op, double, MatRef<const double>, MatRef<const double>, double,
                           MatRef<double>);
template void add_column_sums<float>(float*, MatRef<const float>);
template void add_column_sums<double>(double*, MatRef<const double>);

}  // namespace hoidini::nn
