#include "nn/linear.h"

#include "nn/gemm.h"

namespace hoidini::nn {

template <class T>
LinearW<T> bind_linear(const Binder<T>& b, int64_t in, int64_t out, bool bias) {
  LinearW<T> w;
  w.weight = b.param("weight", {out, in});
  if (bias) w.bias = b.param("bias", {out});
  // In the layout pass the views are empty; keep the shapes so in()/out() still answer.
  if (b.declaring()) w.weight.shape = {out, in};
  return w;
}

template <class T>
void linear_forward(View<T> y, CView<T> x, const LinearW<T>& p, T beta) {
  const int64_t m = x.rows();
  HOI_CHECK(x.cols() == p.in() && y.rows() == m && y.cols() == p.out(), "linear: input ", x.shape.str(),
            " / output ", y.shape.str(), " do not fit weight ", p.weight.shape.str());
  gemm<T>(Op::N, Op::T, T(1), cmat(x), cmat(p.weight), beta, mat(y));
  if (!p.bias.empty()) {
    const T* b = p.bias.data;
    const int64_t n = p.out();
#pragma omp parallel for schedule(static) if (m * n > 32768)
    for (int64_t r = 0; r < m; ++r) {
      T* row = y.data + r * n;
      for (int64_t c = 0; c < n; ++c) row[c] += b[c];
    }
  }
}

template <class T>
void linear_backward(View<T> dx, const LinearW<T>* dp, CView<T> dy, CView<T> x, const LinearW<T>& p,
                     bool accumulate_dx) {
  HOI_CHECK(dy.cols() == p.out() && (!dp || dy.rows() == x.rows()), "linear backward: gradient ",
            dy.shape.str(), " does not fit input ", x.shape.str(), " and weight ", p.weight.shape.str());
  // Weight gradients first: they read dy and x, which dx may alias.
  if (dp) {
    gemm<T>(Op::T, Op::N, T(1), cmat(dy), cmat(x), T(1), mat(dp->weight));
    if (!dp->bias.empty()) add_column_sums(dp->bias.data, cmat(dy));
  }
  if (!dx.empty())
    gemm<T>(Op::N, Op::N, T(1), cmat(dy), cmat(p.weight), accumulate_dx ? T(1) : T(0), mat(dx));
}

#define HOI_INSTANTIATE(T)                                                      \
  template LinearW<T> bind_linear<T>(const Binder<T>&, int64_t, int64_t, bool); \
  template void linear_forward<T>(View<T>, CView<T>, const LinearW<T>&, T);     \
  template void linear_backward<T>(View<T>, const LinearW<T>*, CView<T>, CView<T>, const LinearW<T>&, bool);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::nn
