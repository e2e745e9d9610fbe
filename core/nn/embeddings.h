// Embeddings and fixed encodings of the CPHOI network:
//   token lookup (nn.Embedding), the sinusoidal table (MDM's PositionalEncoding), the timestep
//   embedder (pe[t] -> Linear -> SiLU -> Linear), the NeRF encoding of points, the root-transform
//   features (spec 5.5) and learned type embeddings added to a token group.
#pragma once

#include <cstdint>
#include <vector>

#include "nn/arena.h"
#include "nn/linear.h"
#include "nn/param_store.h"
#include "nn/tensor.h"

namespace hoidini::nn {

// ---- token lookup: y[i] = table[ids[i]] --------------------------------------------------------
template <class T>
void embedding_forward(View<T> y, const int64_t* ids, CView<T> table);
// dtable[ids[i]] += dy[i]
template <class T>
void embedding_backward(View<T> dtable, CView<T> dy, const int64_t* ids);

// ---- sinusoidal table: pe[p, 2i] = sin(p * 10000^(-2i/d)), pe[p, 2i+1] = cos(...) ------------------
// Computed in T the way PyTorch computes it in float32, so the float table matches torch's.
template <class T>
std::vector<T> sinusoidal_table(int64_t max_len, int64_t dim);

// ---- NeRF encoding: [p, sin(2^0 pi p), cos(2^0 pi p), ..., sin(2^(L-1) pi p), cos(...)] -----------
// x [N, 3] -> y [N, 3 * (2L + 1)]
inline int64_t nerf_dim(int64_t freqs) {
  return 3 * (2 * freqs + 1);
}
template <class T>
void nerf_forward(View<T> y, CView<T> x, int64_t freqs);
template <class T>
void nerf_backward(View<T> dx, CView<T> dy, CView<T> x, int64_t freqs);

// ---- root-transform features (spec 5.5): [NeRF_10(t) (63), 6D of R (6), Euler XYZ of R (3)] --------
// tfm [B, 4, 4] (column convention: v' = R v + t) -> y [B, 72]. Condition data: forward only.
constexpr int64_t kRootTransformFeatures = 72;
template <class T>
void root_transform_features(View<T> y, CView<T> tfm);

// ---- timestep embedder: pe[t] -> Linear(d, d) -> SiLU -> Linear(d, d) -----------------------------
template <class T>
struct TimestepEmbedderW {
  LinearW<T> lin0, lin2;  // "time_embed.0", "time_embed.2"
};
template <class T>
TimestepEmbedderW<T> bind_timestep_embedder(const Binder<T>& b, int64_t dim);
template <class T>
struct TimestepTape {
  View<T> pe, hidden_pre, hidden;  // [B, d] each
};
// t [B] integer steps; pe_table [max_len, d]; y [B, d].
template <class T>
void timestep_embedder_forward(View<T> y, const int64_t* t, const std::vector<T>& pe_table,
                               const TimestepEmbedderW<T>& w, TimestepTape<T>& tape);
template <class T>
void timestep_embedder_backward(const TimestepEmbedderW<T>& dw, CView<T> dy, const TimestepEmbedderW<T>& w,
                                const TimestepTape<T>& tape, Arena& scratch);

// ---- type embedding: rows of y += e; de += column sums of dy -------------------------------------
template <class T>
void add_row_vector(View<T> y, CView<T> e);
template <class T>
void add_row_vector_backward(View<T> de, CView<T> dy);

}  // namespace hoidini::nn
