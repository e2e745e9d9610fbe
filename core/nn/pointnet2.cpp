#include "nn/pointnet2.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>
#include <utility>

#include "nn/activations.h"
#include "nn/rng.h"

namespace hoidini::nn {

namespace {

// dx*dx + dy*dy + dz*dz rounded as torch's (a - b).pow(2).sum(-1); this file is built with
// -ffp-contract=off so that no FMA changes which point FPS or the radius test picks.
template <class T>
T sq_dist(const T* a, const T* b) {
  const T dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

// rows [n, 3] of pts picked by idx (local to the cloud) appended to out.
template <class T>
void gather_points(std::vector<T>& out, CView<T> pts, const int64_t* idx, int64_t n) {
  for (int64_t i = 0; i < n; ++i) out.insert(out.end(), pts.data + idx[i] * 3, pts.data + idx[i] * 3 + 3);
}

// For each target, the k nearest sources (ties: lowest index) and normalised inverse-square weights.
template <class T>
void knn_weights(CView<T> src, CView<T> dst, int64_t k, std::vector<int64_t>& idx,
                 std::vector<double>& weights) {
  const int64_t ns = src.rows();
  std::vector<std::pair<T, int64_t>> cand(ns);
  for (int64_t t = 0; t < dst.rows(); ++t) {
    for (int64_t j = 0; j < ns; ++j) cand[j] = {sq_dist(src.data + j * 3, dst.data + t * 3), j};
    std::partial_sort(cand.begin(), cand.begin() + k, cand.end());
    double sum = 0;
    for (int64_t q = 0; q < k; ++q) sum += T(1) / std::max(cand[q].first, T(1e-16));
    for (int64_t q = 0; q < k; ++q) {
      idx.push_back(cand[q].second);
      weights.push_back(static_cast<double>(T(1) / std::max(cand[q].first, T(1e-16))) / sum);
    }
  }
}

// ---- PyG MLP ----------------------------------------------------------------------------------

// t.in[0] holds the input; out receives the last (plain) Linear.
template <class T>
void mlp_forward(View<T> out, const MlpW<T>& w, bool training, Arena& a, MlpTape<T>& t) {
  const int layers = static_cast<int>(w.lins.size());
  HOI_CHECK(layers <= MlpTape<T>::kMaxLayers, "pointnet: MLP of ", layers, " layers exceeds ",
            MlpTape<T>::kMaxLayers);
  t.layers = layers;
  const int64_t m = t.in[0].rows();
  for (int i = 0; i + 1 < layers; ++i) {
    const int64_t c = w.lins[i].out();
    t.pre[i] = a.alloc<T>({m, c});
    t.mean[i] = a.alloc<T>({c});
    t.rstd[i] = a.alloc<T>({c});
    t.in[i + 1] = a.alloc<T>({m, c});
    linear_forward<T>(t.pre[i], t.in[i], w.lins[i]);
    batch_norm_forward<T>(t.in[i + 1], t.mean[i], t.rstd[i], t.pre[i], w.norms[i], training);
    relu_forward<T>(t.in[i + 1], t.in[i + 1]);
  }
  linear_forward<T>(out, t.in[layers - 1], w.lins[layers - 1]);
}

// d_in (empty: not needed) receives the gradient of the MLP's input.
template <class T>
void mlp_backward(View<T> d_in, const MlpW<T>* dw, CView<T> dout, const MlpW<T>& w, const MlpTape<T>& t,
                  bool training, Arena& scratch) {
  CView<T> g = dout;
  for (int i = t.layers - 1;; --i) {
    View<T> dx = i == 0 ? d_in : scratch.alloc<T>({g.rows(), w.lins[i].in()});
    linear_backward<T>(dx, dw ? &dw->lins[i] : nullptr, g, t.in[i], w.lins[i]);
    if (i == 0) return;
    relu_backward<T>(dx, dx, t.in[i]);
    View<T> dz = scratch.alloc<T>(dx.shape);
    batch_norm_backward<T>(dz, dw ? &dw->norms[i - 1] : nullptr, dx, t.pre[i - 1], t.mean[i - 1],
                           t.rstd[i - 1], w.norms[i - 1], training);
    g = dz;
  }
}

// ---- grouping and pooling -----------------------------------------------------------------------

// Edge rows [x_j, pos_j - pos_i] of every centroid i (local index centers[c] among the ns source
// points of its cloud; nc centroids per cloud) and its neighbours j.
template <class T>
void gather_messages(View<T> msg, CView<T> x, CView<T> pos, const std::vector<int64_t>& centers, int64_t ns,
                     int64_t nc, const std::vector<int64_t>& offsets, const std::vector<int64_t>& nbrs) {
  const int64_t cx = x.cols(), cm = cx + 3, n_centroids = static_cast<int64_t>(centers.size());
#pragma omp parallel for schedule(static) if (offsets.back() * cm > 65536)
  for (int64_t c = 0; c < n_centroids; ++c) {
    const int64_t base = c / nc * ns;
    const T* pi = pos.data + (base + centers[c]) * 3;
    for (int64_t e = offsets[c]; e < offsets[c + 1]; ++e) {
      const int64_t j = base + nbrs[e];
      T* row = msg.data + e * cm;
      std::copy_n(x.data + j * cx, cx, row);
      for (int d = 0; d < 3; ++d) row[cx + d] = pos.data[j * 3 + d] - pi[d];
    }
  }
}

// out[s] = max over rows [offsets[s], offsets[s + 1]) of v, per channel; arg = the first row attaining it.
// An empty segment gives 0 with arg = -1 (PyG's scatter-max of nothing), and no gradient.
template <class T>
void segment_max(View<T> out, View<int32_t> arg, CView<T> v, const int64_t* offsets) {
  const int64_t segs = out.rows(), c = v.cols();
#pragma omp parallel for schedule(static) if (v.numel() > 65536)
  for (int64_t s = 0; s < segs; ++s) {
    T* o = out.data + s * c;
    int32_t* a = arg.data + s * c;
    if (offsets[s] == offsets[s + 1]) {
      std::fill_n(o, c, T(0));
      std::fill_n(a, c, -1);
      continue;
    }
    std::copy_n(v.data + offsets[s] * c, c, o);
    std::fill_n(a, c, static_cast<int32_t>(offsets[s]));
    for (int64_t r = offsets[s] + 1; r < offsets[s + 1]; ++r) {
      const T* row = v.data + r * c;
      for (int64_t i = 0; i < c; ++i)
        if (row[i] > o[i]) {
          o[i] = row[i];
          a[i] = static_cast<int32_t>(r);
        }
    }
  }
}

// dv (zeroed) receives dout at the winning rows.
template <class T>
void segment_max_backward(View<T> dv, CView<T> dout, CView<int32_t> arg) {
  const int64_t c = dout.cols();
  for (int64_t s = 0; s < dout.rows(); ++s)
    for (int64_t i = 0; i < c; ++i)
      if (const int32_t r = arg.data[s * c + i]; r >= 0) dv.data[r * c + i] = dout.data[s * c + i];
}

// ---- kNN interpolation --------------------------------------------------------------------------

// Columns [0, src.cols()) of dst (row stride ld) for each of the nt targets per cloud: sum_q w_q src[idx_q].
template <class T>
void interpolate(T* dst, int64_t ld, CView<T> src, int64_t ns, int64_t nt, int64_t k,
                 const std::vector<int64_t>& idx, const std::vector<double>& wts) {
  const int64_t c = src.cols(), rows = static_cast<int64_t>(idx.size()) / k;
#pragma omp parallel for schedule(static) if (rows * c * k > 65536)
  for (int64_t t = 0; t < rows; ++t) {
    T* o = dst + t * ld;
    std::fill_n(o, c, T(0));
    for (int64_t q = 0; q < k; ++q) {
      const T wq = static_cast<T>(wts[t * k + q]);
      const T* s = src.data + (t / nt * ns + idx[t * k + q]) * c;
      for (int64_t i = 0; i < c; ++i) o[i] += wq * s[i];
    }
  }
}

// dsrc (zeroed) += the transpose of interpolate applied to columns [0, dsrc.cols()) of ddst.
template <class T>
void interpolate_backward(View<T> dsrc, const T* ddst, int64_t ld, int64_t ns, int64_t nt, int64_t k,
                          const std::vector<int64_t>& idx, const std::vector<double>& wts) {
  const int64_t c = dsrc.cols(), rows = static_cast<int64_t>(idx.size()) / k;
  for (int64_t t = 0; t < rows; ++t) {
    const T* g = ddst + t * ld;
    for (int64_t q = 0; q < k; ++q) {
      const T wq = static_cast<T>(wts[t * k + q]);
      T* d = dsrc.data + (t / nt * ns + idx[t * k + q]) * c;
      for (int64_t i = 0; i < c; ++i) d[i] += wq * g[i];
    }
  }
}

// Columns [col, col + src.cols()) of every row of dst.
template <class T>
void copy_columns(View<T> dst, int64_t col, CView<T> src) {
  const int64_t c = src.cols(), ld = dst.cols();
  for (int64_t r = 0; r < src.rows(); ++r) std::copy_n(src.data + r * c, c, dst.data + r * ld + col);
}

// dst (+)= columns [col, col + dst.cols()) of src.
template <class T>
void take_columns(View<T> dst, CView<T> src, int64_t col, bool accumulate) {
  const int64_t c = dst.cols(), ld = src.cols();
  for (int64_t r = 0; r < dst.rows(); ++r) {
    const T* s = src.data + r * ld + col;
    T* d = dst.data + r * c;
    for (int64_t i = 0; i < c; ++i) d[i] = accumulate ? d[i] + s[i] : s[i];
  }
}

// dx[j] += columns [0, dx.cols()) of the edge rows whose source is j (inverse of gather_messages).
template <class T>
void scatter_edge_grads(View<T> dx, CView<T> dmsg, int64_t ns, int64_t nc,
                        const std::vector<int64_t>& offsets, const std::vector<int64_t>& nbrs) {
  const int64_t cx = dx.cols(), cm = dmsg.cols(), n_centroids = static_cast<int64_t>(offsets.size()) - 1;
  for (int64_t c = 0; c < n_centroids; ++c) {
    const int64_t base = c / nc * ns;
    for (int64_t e = offsets[c]; e < offsets[c + 1]; ++e) {
      T* d = dx.data + (base + nbrs[e]) * cx;
      const T* g = dmsg.data + e * cm;
      for (int64_t i = 0; i < cx; ++i) d[i] += g[i];
    }
  }
}

std::vector<int64_t> mlp_channels(int64_t in, const std::vector<int64_t>& rest) {
  std::vector<int64_t> ch{in};
  ch.insert(ch.end(), rest.begin(), rest.end());
  return ch;
}

}  // namespace

template <class T>
MlpW<T> bind_mlp(const Binder<T>& b, const std::vector<int64_t>& channels) {
  HOI_CHECK(channels.size() >= 2, "MLP needs at least input and output channels, got ", channels.size());
  MlpW<T> m;
  for (size_t i = 0; i + 1 < channels.size(); ++i) {
    m.lins.push_back(bind_linear(b.scope("lins." + std::to_string(i)), channels[i], channels[i + 1]));
    if (i + 2 < channels.size())
      m.norms.push_back(bind_batch_norm(b.scope("norms." + std::to_string(i) + ".module"), channels[i + 1]));
  }
  return m;
}

template <class T>
PointNetW<T> bind_pointnet(const Binder<T>& b, const PointNetConfig& cfg) {
  HOI_CHECK(!cfg.sa1.empty() && !cfg.sa2.empty() && !cfg.sa3.empty() && !cfg.fp3.empty() && !cfg.fp2.empty(),
            "pointnet: every MLP but FP1 needs at least one layer width");
  PointNetW<T> w;
  w.sa1 = bind_mlp(b.scope("sa1_module.conv.local_nn"), mlp_channels(3 + 3, cfg.sa1));
  w.sa2 = bind_mlp(b.scope("sa2_module.conv.local_nn"), mlp_channels(cfg.sa1.back() + 3, cfg.sa2));
  w.sa3 = bind_mlp(b.scope("sa3_module.nn"), mlp_channels(cfg.sa2.back() + 3, cfg.sa3));
  w.fp3 = bind_mlp(b.scope("fp3_module.nn"), mlp_channels(cfg.sa3.back() + cfg.sa2.back(), cfg.fp3));
  w.fp2 = bind_mlp(b.scope("fp2_module.nn"), mlp_channels(cfg.fp3.back() + cfg.sa1.back(), cfg.fp2));
  std::vector<int64_t> fp1 = mlp_channels(cfg.fp2.back() + 3, cfg.fp1);
  fp1.push_back(cfg.out_dim);
  w.fp1 = bind_mlp(b.scope("fp1_module.nn"), fp1);
  return w;
}

int64_t fps_count(int64_t n, double ratio) {
  return static_cast<int64_t>(std::ceil(static_cast<float>(n) * static_cast<float>(ratio)));
}

template <class T>
std::vector<int64_t> farthest_point_sampling(CView<T> pts, int64_t count, int64_t start) {
  const int64_t n = pts.rows();
  HOI_CHECK(pts.cols() == 3 && count >= 1 && count <= n && start >= 0 && start < n, "fps: ", count,
            " samples from ", pts.shape.str(), " starting at ", start);
  std::vector<int64_t> out{start};
  std::vector<T> dist(n);
  for (int64_t j = 0; j < n; ++j) dist[j] = sq_dist(pts.data + j * 3, pts.data + start * 3);
  for (int64_t i = 1; i < count; ++i) {
    int64_t best = 0;
    for (int64_t j = 1; j < n; ++j)
      if (dist[j] > dist[best]) best = j;
    out.push_back(best);
    for (int64_t j = 0; j < n; ++j)
      dist[j] = std::min(dist[j], sq_dist(pts.data + j * 3, pts.data + best * 3));
  }
  return out;
}

template <class T>
void radius_neighbors(CView<T> src, CView<T> centers, double r, int64_t max_neighbors,
                      std::vector<int64_t>& offsets, std::vector<int64_t>& nbrs) {
  HOI_CHECK(src.cols() == 3 && centers.cols() == 3, "radius: points ", src.shape.str(), ", centres ",
            centers.shape.str());
  if (offsets.empty()) offsets.push_back(0);
  const T r2 = static_cast<T>(r * r);
  for (int64_t c = 0; c < centers.rows(); ++c) {
    int64_t found = 0;
    for (int64_t j = 0; j < src.rows() && found < max_neighbors; ++j)
      if (sq_dist(src.data + j * 3, centers.data + c * 3) < r2) {
        nbrs.push_back(j);
        ++found;
      }
    offsets.push_back(static_cast<int64_t>(nbrs.size()));
  }
}

template <class T>
PointNetGraph build_pointnet_graph(CView<T> pos, const PointNetConfig& cfg, uint64_t seed) {
  HOI_CHECK(pos.shape.rank == 3, "pointnet: positions ", pos.shape.str(), ", expected [B, N, 3]");
  const int64_t batch = pos.shape[0], n0 = pos.shape[1], n1 = fps_count(n0, cfg.sa1_ratio);
  Rng rng(seed);
  std::vector<int64_t> starts1, starts2;
  for (int64_t b = 0; b < batch; ++b) {
    starts1.push_back(rng.uniform_int(n0));
    starts2.push_back(rng.uniform_int(n1));
  }
  return build_pointnet_graph(pos, cfg, starts1, starts2);
}

template <class T>
PointNetGraph build_pointnet_graph(CView<T> pos, const PointNetConfig& cfg,
                                   const std::vector<int64_t>& starts1, const std::vector<int64_t>& starts2) {
  HOI_CHECK(pos.shape.rank == 3 && pos.shape[2] == 3, "pointnet: positions ", pos.shape.str(),
            ", expected [B, N, 3]");
  PointNetGraph g;
  g.batch = pos.shape[0];
  g.n0 = pos.shape[1];
  g.n1 = fps_count(g.n0, cfg.sa1_ratio);
  g.n2 = fps_count(g.n1, cfg.sa2_ratio);
  g.k2 = std::min(cfg.fp_k, g.n2);
  g.k1 = std::min(cfg.fp_k, g.n1);
  HOI_CHECK(
      static_cast<int64_t>(starts1.size()) == g.batch && static_cast<int64_t>(starts2.size()) == g.batch,
      "pointnet: ", starts1.size(), " / ", starts2.size(), " FPS starts for a batch of ", g.batch);
  for (int64_t b = 0; b < g.batch; ++b) {
    const CView<T> p0 = pos.slice(b);
    const std::vector<int64_t> i1 = farthest_point_sampling(p0, g.n1, starts1[b]);
    std::vector<T> q1, q2;
    gather_points(q1, p0, i1.data(), g.n1);
    const CView<T> p1(q1.data(), {g.n1, 3});
    const std::vector<int64_t> i2 = farthest_point_sampling(p1, g.n2, starts2[b]);
    gather_points(q2, p1, i2.data(), g.n2);
    const CView<T> p2(q2.data(), {g.n2, 3});
    g.idx1.insert(g.idx1.end(), i1.begin(), i1.end());
    g.idx2.insert(g.idx2.end(), i2.begin(), i2.end());
    radius_neighbors(p0, p1, cfg.sa1_radius, cfg.max_neighbors, g.nbr1_offsets, g.nbr1);
    radius_neighbors(p1, p2, cfg.sa2_radius, cfg.max_neighbors, g.nbr2_offsets, g.nbr2);
    knn_weights(p2, p1, g.k2, g.knn2, g.knn2_w);
    knn_weights(p1, p0, g.k1, g.knn1, g.knn1_w);
  }
  return g;
}

template <class T>
void pointnet_forward(View<T> out, CView<T> pos, CView<T> normals, const PointNetGraph& g,
                      const PointNetW<T>& w, const PointNetConfig& cfg, const RunMode& mode, Arena& arena,
                      PointNetTape<T>* tape) {
  const int64_t B = g.batch, n0 = g.n0, n1 = g.n1, n2 = g.n2;
  check_shape(pos.shape, {B, n0, 3}, "pointnet positions");
  check_shape(normals.shape, {B, n0, 3}, "pointnet normals");
  check_shape(out.shape, {B, n0, cfg.out_dim}, "pointnet output");
  PointNetTape<T> local;
  PointNetTape<T>& t = tape ? *tape : local;
  std::optional<ArenaScope> release;
  if (!tape) release.emplace(arena);
  const bool train = mode.training;
  t.training = train;
  const int64_t c1 = w.sa1.lins.back().out(), c2 = w.sa2.lins.back().out(), c3 = w.sa3.lins.back().out();
  const int64_t f3 = w.fp3.lins.back().out(), f2 = w.fp2.lins.back().out();
  const CView<T> p0 = pos.reshape({B * n0, 3}), nrm = normals.reshape({B * n0, 3});

  // Positions of the sampled levels.
  View<T> p1 = arena.alloc<T>({B * n1, 3}), p2 = arena.alloc<T>({B * n2, 3});
  for (int64_t i = 0; i < B * n1; ++i)
    std::copy_n(p0.data + (i / n1 * n0 + g.idx1[i]) * 3, 3, p1.data + i * 3);
  for (int64_t i = 0; i < B * n2; ++i)
    std::copy_n(p1.data + (i / n2 * n1 + g.idx2[i]) * 3, 3, p2.data + i * 3);

  // SA1, SA2: messages of all edges of the batch as one matrix, then max per centroid.
  const int64_t e1 = g.nbr1_offsets.back(), e2 = g.nbr2_offsets.back();
  t.sa1.in[0] = arena.alloc<T>({e1, 3 + 3});
  gather_messages<T>(t.sa1.in[0], nrm, p0, g.idx1, n0, n1, g.nbr1_offsets, g.nbr1);
  View<T> msg1 = arena.alloc<T>({e1, c1}), x1 = arena.alloc<T>({B * n1, c1});
  mlp_forward(msg1, w.sa1, train, arena, t.sa1);
  t.sa1_arg = arena.alloc<int32_t>({B * n1, c1});
  segment_max<T>(x1, t.sa1_arg, msg1, g.nbr1_offsets.data());

  t.sa2.in[0] = arena.alloc<T>({e2, c1 + 3});
  gather_messages<T>(t.sa2.in[0], x1, p1, g.idx2, n1, n2, g.nbr2_offsets, g.nbr2);
  View<T> msg2 = arena.alloc<T>({e2, c2}), x2 = arena.alloc<T>({B * n2, c2});
  mlp_forward(msg2, w.sa2, train, arena, t.sa2);
  t.sa2_arg = arena.alloc<int32_t>({B * n2, c2});
  segment_max<T>(x2, t.sa2_arg, msg2, g.nbr2_offsets.data());

  // SA3: MLP([x, pos]) per level-2 point, max over each cloud.
  t.sa3.in[0] = arena.alloc<T>({B * n2, c2 + 3});
  copy_columns<T>(t.sa3.in[0], 0, x2);
  copy_columns<T>(t.sa3.in[0], c2, p2);
  View<T> h3 = arena.alloc<T>({B * n2, c3}), x3 = arena.alloc<T>({B, c3});
  mlp_forward(h3, w.sa3, train, arena, t.sa3);
  View<int64_t> cloud_offsets = arena.alloc<int64_t>({B + 1});
  for (int64_t b = 0; b <= B; ++b) cloud_offsets[b] = b * n2;
  t.sa3_arg = arena.alloc<int32_t>({B, c3});
  segment_max<T>(x3, t.sa3_arg, h3, cloud_offsets.data);

  // FP3: the global feature at every level-2 point, with the SA2 skip.
  t.fp3.in[0] = arena.alloc<T>({B * n2, c3 + c2});
  for (int64_t i = 0; i < B * n2; ++i)
    std::copy_n(x3.data + i / n2 * c3, c3, t.fp3.in[0].data + i * (c3 + c2));
  copy_columns<T>(t.fp3.in[0], c3, x2);
  View<T> y3 = arena.alloc<T>({B * n2, f3});
  mlp_forward(y3, w.fp3, train, arena, t.fp3);

  // FP2: level 2 -> level 1, with the SA1 skip.
  t.fp2.in[0] = arena.alloc<T>({B * n1, f3 + c1});
  interpolate<T>(t.fp2.in[0].data, f3 + c1, y3, n2, n1, g.k2, g.knn2, g.knn2_w);
  copy_columns<T>(t.fp2.in[0], f3, x1);
  View<T> y2 = arena.alloc<T>({B * n1, f2});
  mlp_forward(y2, w.fp2, train, arena, t.fp2);

  // FP1: level 1 -> level 0, with the input normals.
  t.fp1.in[0] = arena.alloc<T>({B * n0, f2 + 3});
  interpolate<T>(t.fp1.in[0].data, f2 + 3, y2, n1, n0, g.k1, g.knn1, g.knn1_w);
  copy_columns<T>(t.fp1.in[0], f2, nrm);
  mlp_forward(out.reshape({B * n0, cfg.out_dim}), w.fp1, train, arena, t.fp1);
}

template <class T>
void pointnet_backward(View<T> d_normals, const PointNetW<T>* dw, CView<T> dout, const PointNetGraph& g,
                       const PointNetW<T>& w, const PointNetConfig& cfg, const PointNetTape<T>& tape,
                       Arena& scratch) {
  const int64_t B = g.batch, n0 = g.n0, n1 = g.n1, n2 = g.n2;
  check_shape(dout.shape, {B, n0, cfg.out_dim}, "pointnet output gradient");
  const bool want_dn = !d_normals.empty();
  if (want_dn) check_shape(d_normals.shape, {B, n0, 3}, "pointnet normals gradient");
  if (!want_dn && !dw) return;
  ArenaScope release(scratch);
  const bool train = tape.training;
  const int64_t c1 = w.sa1.lins.back().out(), c2 = w.sa2.lins.back().out(), c3 = w.sa3.lins.back().out();
  const int64_t f3 = w.fp3.lins.back().out(), f2 = w.fp2.lins.back().out();
  const View<T> dn = want_dn ? d_normals.reshape({B * n0, 3}) : View<T>();

  // FP1 -> the normals skip and level-1 features.
  View<T> d_in1 = scratch.alloc<T>({B * n0, f2 + 3});
  mlp_backward<T>(d_in1, dw ? &dw->fp1 : nullptr, dout.reshape({B * n0, cfg.out_dim}), w.fp1, tape.fp1, train,
                  scratch);
  if (want_dn) take_columns<T>(dn, d_in1, f2, false);
  View<T> d_y2 = scratch.zeros<T>({B * n1, f2});
  interpolate_backward<T>(d_y2, d_in1.data, f2 + 3, n1, n0, g.k1, g.knn1, g.knn1_w);

  // FP2 -> the SA1 skip and level-2 features.
  View<T> d_in2 = scratch.alloc<T>({B * n1, f3 + c1});
  mlp_backward<T>(d_in2, dw ? &dw->fp2 : nullptr, d_y2, w.fp2, tape.fp2, train, scratch);
  View<T> d_x1 = scratch.alloc<T>({B * n1, c1});
  take_columns<T>(d_x1, d_in2, f3, false);
  View<T> d_y3 = scratch.zeros<T>({B * n2, f3});
  interpolate_backward<T>(d_y3, d_in2.data, f3 + c1, n2, n1, g.k2, g.knn2, g.knn2_w);

  // FP3 -> the SA2 skip and the global feature (summed over the points it was copied to).
  View<T> d_in3 = scratch.alloc<T>({B * n2, c3 + c2});
  mlp_backward<T>(d_in3, dw ? &dw->fp3 : nullptr, d_y3, w.fp3, tape.fp3, train, scratch);
  View<T> d_x2 = scratch.alloc<T>({B * n2, c2}), d_x3 = scratch.zeros<T>({B, c3});
  take_columns<T>(d_x2, d_in3, c3, false);
  for (int64_t i = 0; i < B * n2; ++i) {
    T* d = d_x3.data + i / n2 * c3;
    const T* s = d_in3.data + i * (c3 + c2);
    for (int64_t c = 0; c < c3; ++c) d[c] += s[c];
  }

  // SA3 (positions get no gradient).
  View<T> d_h3 = scratch.zeros<T>({B * n2, c3});
  segment_max_backward<T>(d_h3, d_x3, tape.sa3_arg);
  View<T> d_in_sa3 = scratch.alloc<T>({B * n2, c2 + 3});
  mlp_backward<T>(d_in_sa3, dw ? &dw->sa3 : nullptr, d_h3, w.sa3, tape.sa3, train, scratch);
  take_columns<T>(d_x2, d_in_sa3, 0, true);

  // SA2 -> level-1 features through the edges.
  View<T> d_msg2 = scratch.zeros<T>({g.nbr2_offsets.back(), c2});
  segment_max_backward<T>(d_msg2, d_x2, tape.sa2_arg);
  View<T> d_in_sa2 = scratch.alloc<T>({g.nbr2_offsets.back(), c1 + 3});
  mlp_backward<T>(d_in_sa2, dw ? &dw->sa2 : nullptr, d_msg2, w.sa2, tape.sa2, train, scratch);
  scatter_edge_grads<T>(d_x1, d_in_sa2, n1, n2, g.nbr2_offsets, g.nbr2);

  // SA1 -> the normals through the edges.
  View<T> d_msg1 = scratch.zeros<T>({g.nbr1_offsets.back(), c1});
  segment_max_backward<T>(d_msg1, d_x1, tape.sa1_arg);
  View<T> d_in_sa1 = want_dn ? scratch.alloc<T>({g.nbr1_offsets.back(), 3 + 3}) : View<T>();
  mlp_backward<T>(d_in_sa1, dw ? &dw->sa1 : nullptr, d_msg1, w.sa1, tape.sa1, train, scratch);
  if (want_dn) scatter_edge_grads<T>(dn, d_in_sa1, n0, n1, g.nbr1_offsets, g.nbr1);
}

#define HOI_INSTANTIATE(T)                                                                                  \
  template MlpW<T> bind_mlp<T>(const Binder<T>&, const std::vector<int64_t>&);                              \
  template PointNetW<T> bind_pointnet<T>(const Binder<T>&, const PointNetConfig&);                          \
  template std::vector<int64_t> farthest_point_sampling<T>(CView<T>, int64_t, int64_t);                     \
  template void radius_neighbors<T>(CView<T>, CView<T>, double, int64_t, std::vector<int64_t>&,             \
                                    std::vector<int64_t>&);                                                 \
  template PointNetGraph build_pointnet_graph<T>(CView<T>, const PointNetConfig&, uint64_t);                \
  template PointNetGraph build_pointnet_graph<T>(CView<T>, const PointNetConfig&,                           \
                                                 const std::vector<int64_t>&, const std::vector<int64_t>&); \
  template void pointnet_forward<T>(View<T>, CView<T>, CView<T>, const PointNetGraph&, const PointNetW<T>&, \
                                    const PointNetConfig&, const RunMode&, Arena&, PointNetTape<T>*);       \
  template void pointnet_backward<T>(View<T>, const PointNetW<T>*, CView<T>, const PointNetGraph&,          \
                                     const PointNetW<T>&, const PointNetConfig&, const PointNetTape<T>&,    \
                                     Arena&);
HOI_INSTANTIATE(float)
HOI_INSTANTIATE(double)
#undef HOI_INSTANTIATE

}  // namespace hoidini::nn
