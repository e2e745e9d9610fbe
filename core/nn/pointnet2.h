// The PointNet++ per-point object encoder of spec 5.7 (PyG's segmentation layout):
//   SA1 (FPS ratio 0.2, radius 0.2 m, <= 64 neighbours, PointNetConv with max aggregation,
//        message MLP([x_j, pos_j - pos_i]))                                       N  -> n1
//   SA2 (FPS ratio 0.25, radius 0.4 m)                                            n1 -> n2
//   SA3 (global: MLP([x, pos]) then max over the cloud, placed at pos = 0)         n2 -> 1
//   FP3 (kNN k=1 from the global point, concat SA2 features), FP2 (k=3, concat SA1),
//   FP1 (k=3, concat the input normals) -> per-point features [N, out_dim].
// Every MLP is PyG's MLP: Linear -> BatchNorm1d -> ReLU for hidden layers, a plain last Linear.
// Parameter names follow the reference state_dict under the binder's scope, e.g.
//   sa1_module.conv.local_nn.lins.0.weight, sa1_module.conv.local_nn.norms.0.module.running_var,
//   sa3_module.nn.lins.2.bias, fp1_module.nn.lins.2.weight.
//
// Sampling (FPS, radius grouping, kNN) is index data computed once per cloud by
// build_pointnet_graph; forward and backward take it as given (gradients do not flow through
// the choice of neighbours, and positions get no gradient).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "nn/arena.h"
#include "nn/batch_norm.h"
#include "nn/linear.h"
#include "nn/param_store.h"
#include "nn/run_mode.h"
#include "nn/tensor.h"

namespace hoidini::nn {

struct PointNetConfig {
  int64_t out_dim = 512;
  // Hidden and output widths of each MLP after its input (spec 5.7 defaults); the input widths
  // follow from them: SA1 3+3, SA2 sa1.back()+3, SA3 sa2.back()+3, FP3 sa3.back()+sa2.back(),
  // FP2 fp3.back()+sa1.back(), FP1 fp2.back()+3 -> [fp1..., out_dim].
  std::vector<int64_t> sa1 = {64, 64, 128}, sa2 = {128, 128, 256}, sa3 = {256, 512, 1024};
  std::vector<int64_t> fp3 = {256, 256}, fp2 = {256, 128}, fp1 = {128, 128};
  double sa1_ratio = 0.2, sa1_radius = 0.2, sa2_ratio = 0.25, sa2_radius = 0.4;
  int64_t max_neighbors = 64;
  int64_t fp_k = 3;
};

// PyG MLP: lins[i], norms[i] for every layer but the last.
template <class T>
struct MlpW {
  std::vector<LinearW<T>> lins;
  std::vector<BatchNormW<T>> norms;
};
template <class T>
MlpW<T> bind_mlp(const Binder<T>& b, const std::vector<int64_t>& channels);  // channels = [in, h1, ..., out]

template <class T>
struct PointNetW {
  MlpW<T> sa1, sa2, sa3, fp3, fp2, fp1;
};
template <class T>
PointNetW<T> bind_pointnet(const Binder<T>& b, const PointNetConfig& cfg);

// Sampling and neighbourhoods of a batch of clouds with the same point count. Indices are local
// to their cloud.
struct PointNetGraph {
  int64_t batch = 0, n0 = 0, n1 = 0, n2 = 0;  // points per cloud at levels 0, 1, 2
  std::vector<int64_t> idx1;                  // [batch, n1]: FPS picks among level-0 points
  std::vector<int64_t> idx2;                  // [batch, n2]: FPS picks among level-1 points
  // Radius neighbourhoods in scan order (CSR over the batch * n1 / batch * n2 centroids).
  std::vector<int64_t> nbr1_offsets, nbr1;  // level-0 neighbours of each level-1 centroid
  std::vector<int64_t> nbr2_offsets, nbr2;  // level-1 neighbours of each level-2 centroid
  // kNN interpolation sources, nearest first, with the weights w / sum(w), w = 1 / max(d^2, 1e-16):
  // FP2 reads k2 level-2 points for each level-1 point, FP1 k1 level-1 points for each level-0 point.
  // (FP3 spreads the single global feature, whose weight is 1.)
  int64_t k2 = 0, k1 = 0;
  std::vector<int64_t> knn2, knn1;  // [batch * n1, k2], [batch * n0, k1]
  std::vector<double> knn2_w, knn1_w;
};

// ceil(ratio * n) computed in float32, as torch-cluster's fps does (so ceil(0.3 * 50) is 16, not 15).
int64_t fps_count(int64_t n, double ratio);
// Farthest point sampling of `count` points from pts [n, 3] starting at `start`; ties take the lowest index.
template <class T>
std::vector<int64_t> farthest_point_sampling(CView<T> pts, int64_t count, int64_t start);
// Appends, for each centre, the points of src with squared distance < r^2 in increasing index order
// (at most max_neighbors) to nbrs, and the running end to offsets (which starts as {0} when empty).
template <class T>
void radius_neighbors(CView<T> src, CView<T> centers, double r, int64_t max_neighbors,
                      std::vector<int64_t>& offsets, std::vector<int64_t>& nbrs);
// FPS starts are drawn per cloud from `seed`; or given explicitly (starts1 [batch], starts2 [batch]).
template <class T>
PointNetGraph build_pointnet_graph(CView<T> pos, const PointNetConfig& cfg, uint64_t seed);
template <class T>
PointNetGraph build_pointnet_graph(CView<T> pos, const PointNetConfig& cfg,
                                   const std::vector<int64_t>& starts1, const std::vector<int64_t>& starts2);

// What one MLP's backward needs: the input of every layer (past the first, the previous layer's ReLU
// output, which is positive exactly where the ReLU passes the gradient), and each hidden layer's
// Linear output with the BatchNorm statistics it was normalised with.
template <class T>
struct MlpTape {
  static constexpr int kMaxLayers = 8;
  int layers = 0;
  std::array<View<T>, kMaxLayers> in, pre, mean, rstd;
};

// What backward needs; views live in the arena passed to forward.
template <class T>
struct PointNetTape {
  bool training = false;
  MlpTape<T> sa1, sa2, sa3, fp3, fp2, fp1;
  // Per output row and channel, the row that won the max: an edge for SA1/SA2, a level-2 point for SA3.
  View<int32_t> sa1_arg, sa2_arg, sa3_arg;
};

// pos, normals [B, N, 3] -> out [B, N, out_dim]. In training BatchNorm uses batch statistics over
// all rows of the batch (and updates the running statistics of w). A null tape releases every
// intermediate before returning (inference).
template <class T>
void pointnet_forward(View<T> out, CView<T> pos, CView<T> normals, const PointNetGraph& g,
                      const PointNetW<T>& w, const PointNetConfig& cfg, const RunMode& mode, Arena& arena,
                      PointNetTape<T>* tape);
// Accumulates parameter gradients into dw; writes d_normals when not empty.
template <class T>
void pointnet_backward(View<T> d_normals, const PointNetW<T>* dw, CView<T> dout, const PointNetGraph& g,
                       const PointNetW<T>& w, const PointNetConfig& cfg, const PointNetTape<T>& tape,
                       Arena& scratch);

}  // namespace hoidini::nn
