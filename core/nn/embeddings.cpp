#include "nn/embeddings.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "nn/activations.h"
#include "nn/gemm.h"

namespace hoidini::nn {

template <class T>
void embedding_forward(View<T> y, const int64_t* ids, CView<T> table) {
  const int64_t n = y.rows(), d = table.cols(), vocab = table.rows();
  HOI_CHECK(y.cols() == d, "embedding: output ", y.shape.str(), " vs table ", table.shape.str());
  for (int64_t i = 0; i < n; ++i) {
    HOI_CHECK(ids[i] >= 0 && ids[i] < vocab, "embedding: id ", ids[i], " outside the table of ", vocab);
    std::memcpy(y.data + i * d, table.data + ids[i] * d, sizeof(T) * d);
  }
}

template <class T>
void embedding_backward(View<T> dtable, CView<T> dy, const int64_t* ids) {
  const int64_t n = dy.rows(), d = dtable.cols();
  for (int64_t i = 0; i < n; ++i) {
    T* row = dtable.data + ids[i] * d;
    for (int64_t c = 0; c < d; ++c) row[c] += dy.data[i * d + c];
  }
}

template <class T>
std::vector<T> sinusoidal_table(int64_t max_len, int64_t dim) {
  HOI_CHECK(dim % 2 == 0, "sinusoidal table: dimension ", dim, " must be even");
  std::vector<T> pe(static_cast<size_t>(max_len * dim));
  const T scale = T(-std::log(10000.0) / static_cast<double>(dim));
  for (int64_t i = 0; i < dim / 2; ++i) {
    const T div = std::exp(T(2 * i) * scale);
    for (int64_t p = 0; p < max_len; ++p) {
      const T a = T(p) * div;
      pe[p * dim + 2 * i] = std::sin(a);
      pe[p * dim + 2 * i + 1] = std::cos(a);
    }
  }
  return pe;
}

template <class T>
void nerf_forward(View<T> y, CView<T> x, int64_t freqs) {
  const int64_t n = x.rows(), od = nerf_dim(freqs);
  HOI_CHECK(x.cols() == 3 && y.rows() == n && y.cols() == od, "nerf: input ", x.shape.str(), " output ",
            y.shape.str());
  for (int64_t r = 0; r < n; ++r) {
    const T* p = x.data + r * 3;
    T* o = y.data + r * od;
    for (int c = 0; c < 3; ++c) o[c] = p[c];
    for (int64_t k = 0; k < freqs; ++k) {
      const T f = T(std::ldexp(M_PI, static_cast<int>(k)));
      for (int c = 0; c < 3; ++c) {
        o[3 + 6 * k + c] = std::sin(f * p[c]);
        o[6 + 6 * k + c] = std::cos(f * p[c]);
      }
    }
  }
}

template <class T>
void nerf_backward(View<T> dx, CView<T> dy, CView<T> x, int64_t freqs) {
  const int64_t n = x.rows(), od = nerf_dim(freqs);
  HOI_CHECK(x.cols() == 3 && dx.numel() == x.numel() && dy.rows() == n && dy.cols() == od,
            "nerf backward: input ", x.shape.str(), " gradient ", dy.shape.str());
  for (int64_t r = 0; r < n; ++r) {
    const T* p = x.data + r * 3;
    const T* g = dy.data + r * od;
    for (int c = 0; c < 3; ++c) {
      T acc = g[c];
      for (int64_t k = 0; k < freqs; ++k) {
        const T f = T(std::ldexp(M_PI, static_cast<int>(k)));
        acc += g[3 + 6 * k + c] * f * std::cos(f * p[c]) - g[6 + 6 * k + c] * f * std::sin(f * p[c]);
      }
      dx.data[r * 3 + c] = acc;
    }
  }
}

template <class T>
void root_transform_features(View<T> y, CView<T> tfm) {
  const int64_t b = tfm.numel() / 16;
  HOI_CHECK(tfm.numel() == b * 16 && y.rows() == b && y.cols() == kRootTransformFeatures,
            "root transform features: input ", tfm.shape.str(), " output ", y.shape.str());
  for (int64_t i = 0; i < b; ++i) {
    const T* m = tfm.data + i * 16;  // row-major 4x4
    auto R = [m](int r, int c) { return m[r * 4 + c]; };
    T* o = y.data + i * kRootTransformFeatures;
    const T t[3] = {R(0, 3), R(1, 3), R(2, 3)};
    nerf_forward<T>(View<T>(o, {1, nerf_dim(10)}), CView<T>(t, {1, 3}), 10);
    T* r6 = o + nerf_dim(10);
    for (int c = 0; c < 3; ++c) {
      r6[c] = R(0, c);
      r6[3 + c] = R(1, c);
    }
    // Euler XYZ (R = Rx(x) Ry(y) Rz(z)): x = atan2(-R12, R22), y = asin(R02), z = atan2(-R01, R00).
    T* e = r6 + 6;
    e[0] = std::atan2(-R(1, 2), R(2, 2));
    e[1] = std::asin(std::clamp(R(0, 2), T(-1), T(1)));
    e[2] = std::atan2(-R(0, 1), R(0, 0));
  }
}

template <class T>
TimestepEmbedderW<T> bind_timestep_embedder(const Binder<T>& b, int64_t dim) {
  return {bind_linear(b.scope("time_embed.0"), dim, dim), bind_linear(b.scope("time_embed.2"), dim, dim)};
}

template <class T>
void timestep_embedder_forward(View<T> y, const int64_t* t, const std::vector<T>& pe_table,
                               const TimestepEmbedderW<T>& w, TimestepTape<T>& tape) {
  const int64_t b = y.rows(), d = y.cols();
  const int64_t max_len = static_cast<int64_t>(pe_table.size()) / d;
  for (int64_t i = 0; i < b; ++i) {
    HOI_CHECK(t[i] >= 0 && t[i] < max_len, "timestep ", t[i], " outside the positional table of ", max_len);
    std::memcpy(tape.pe.data + i * d, pe_table.data() + t[i] * d, sizeof(T) * d);
  }
  linear_forward<T>(tape.hidden_pre, tape.pe, w.lin0);
  silu_forward<T>(tape.hidden, tape.hidden_pre);
  linear_forward<T>(y, tape.hidden, w.lin2);
}

template <class T>
void timestep_embedder_backward(const TimestepEmbedderW<T>& dw, CView<T> dy, const TimestepEmbedderW<T>& w,
                                const TimestepTape<T>& tape, Arena& scratch) {
  ArenaScope scope(scratch);
  View<T> dh = scratch.alloc<T>(tape.hidden.shape);
  linear_backward<T>(dh, &dw.lin2, dy, tape.hidden, w.lin2);
  silu_backward<T>(dh, dh, tape.hidden_pre);
  linear_backward<T>(View<T>{}, &dw.lin0, dh, tape.pe, w.lin0);
}

template <class T>
void add_row_vector(View<T> y, CView<T> e) {
  const int64_t n = y.rows(), d = y.cols();
  HOI_CHECK(e.numel() == d, "type embedding: ", e.shape.str(), " vs rows of ", d);
  for (int64_t r = 0; r < n; ++r)
    for (int64_t c = 0; c < d; ++c) y.data[r * d + c] += e.data[c];
}

template <class T>
void add_row_vector_backward(View<T> de, CView<T> dy) {
  HOI_CHECK(de.numel() == dy.cols(), "type embedding backward: ", de.shape.str(), " vs rows of ", dy.cols());
  add_column_sums<T>(de.data, cmat(dy));
}

#define HOI_INSTANTIATE(T)                                                                                  \
  template void embedding_forward<T>(View<T>, const int64_t*, CView<T>);                                    \
  template void embedding_backward<T>(View<T>, CView<T>, const int64_t*);                                   \
  template std::vector<T> sinusoidal_table<T>(int64_t, int64_t);                                            \
  template void nerf_forward<T>(View<T>, CView<T>, int64_t);                                                \
  template void nerf_backward<T>(View<T>, CView<T>, CView<T>, int64_t);                                     \
  template void root_transform_features<T>(View<T>, CView<T>);                                              \
  template TimestepEmbedderW<T> bind_timestep_embedder<T>(const Binder<T>&, int64_t);                       \
  template void timestep_embedder_forward<T>(View<T>, const int64_t*, const std::vector<T>&,                \
                                             const TimestepEmbedderW<T>&, TimestepTape<T>&);                \
  template void timestep_embedder_backward<T>(const TimestepEmbedderW<T>&, CView<T>,                        \
                                              const TimestepEmbedderW<T>&, const TimestepTape<T>&, Arena&); \
  template void add_row_vector<T>(View<T>, CView<T>);                                                       \
  template void add_row_vector_backward<T>(View<T>, CView<T>);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::nn
