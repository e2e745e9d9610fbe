#include "support/cphoi_fixture.h"

#include <cmath>

#include "geometry/sampling.h"
#include "nn/init.h"
#include "support/meshes.h"

namespace hoidini::test {

nn::CphoiConfig tiny_cphoi_config() {
  nn::CphoiConfig c;
  c.latent_dim = 16;
  c.layers = 2;
  c.heads = 2;
  c.ff = 24;
  c.n_feats = 13;
  c.context_len = 3;
  c.pred_len = 4;
  c.n_points = 24;
  c.dropout = 0.1;
  c.pointnet.out_dim = 8;
  c.pointnet.sa1 = {8, 8};
  c.pointnet.sa2 = {8, 12};
  c.pointnet.sa3 = {12, 16};
  c.pointnet.fp3 = {12};
  c.pointnet.fp2 = {10};
  c.pointnet.fp1 = {8};
  c.pointnet.sa1_radius = 0.5;
  c.pointnet.sa2_radius = 0.9;
  c.text_encoder = "compact";
  c.compact_text.dim = 8;
  c.compact_text.layers = 1;
  c.compact_text.heads = 2;
  c.compact_text.ff = 12;
  c.compact_text.max_len = 8;
  c.compact_text.dropout = 0.1;
  c.compact_text.vocab =
      nn::WordTokenizer::build_vocab({"a person lifts the mug", "the person drinks from a cup"}, 64);
  return c;
}

template <class T>
CphoiFixture<T>::CphoiFixture(int64_t b, uint64_t seed, nn::CphoiConfig config)
    : cfg(std::move(config)), params(nn::cphoi_layout(cfg)), grads(params.layout()), batch(b) {
  nn::init_default(params, seed);
  nn::Rng rng(seed + 1);
  // Off the default init: biases and norm parameters that start at 0 or 1 would hide gradient errors.
  for (size_t i = 0; i < params.layout().entries().size(); ++i) {
    const bool var = params.layout().entries()[i].name.find("running_var") != std::string::npos;
    for (auto& v : params.at(i)) v = var ? T(0.5 + rng.uniform()) : v + T(0.05 * rng.normal());
  }
  net = std::make_unique<nn::Cphoi<T>>(cfg, params, &grads);
  const int64_t n = cfg.n_points;
  // Each sample's cloud: surface samples of a sphere of its own radius (0.3-0.4 m: the tiny PointNet++
  // radii are scaled to it).
  for (int64_t i = 0; i < b; ++i) {
    const auto cloud =
        geometry::sample_surface(icosphere(static_cast<float>(0.3 + 0.1 * rng.uniform()), 2), n, rng);
    points.insert(points.end(), cloud.points.begin(), cloud.points.end());
    normals.insert(normals.end(), cloud.normals.begin(), cloud.normals.end());
  }
  tfm.assign(b * 16, T(0));
  for (int64_t s = 0; s < b; ++s) {
    const double yaw = rng.uniform(-3, 3);
    T* m = tfm.data() + s * 16;
    m[0] = T(std::cos(yaw)), m[1] = T(-std::sin(yaw)), m[4] = T(std::sin(yaw)), m[5] = T(std::cos(yaw));
    m[10] = m[15] = T(1);
    m[3] = T(rng.normal()), m[7] = T(rng.normal()), m[11] = T(0.9);
  }
  x_t.resize(b * cfg.pred_len * cfg.n_feats);
  prefix.resize(b * cfg.context_len * cfg.n_feats);
  for (auto& v : x_t) v = T(rng.normal());
  for (auto& v : prefix) v = T(rng.normal());
  const char* texts[] = {"a person lifts the mug", "the person drinks from a cup slowly", "a person"};
  for (int64_t s = 0; s < b; ++s) prompts.push_back(texts[s % 3]);
  graph =
      nn::build_pointnet_graph<T>(nn::CView<T>(points.data(), nn::Shape{b, n, 3}), cfg.pointnet, seed + 2);
}

template <class T>
nn::CphoiCondition<T> CphoiFixture<T>::condition(nn::Arena& arena, const nn::RunMode& mode, bool record) {
  const int64_t n = cfg.n_points;
  nn::CphoiCondition<T> c;
  c.root_tfm = nn::CView<T>(tfm.data(), nn::Shape{batch, 4, 4});
  c.points = nn::CView<T>(points.data(), nn::Shape{batch, n, 3});
  c.normals = nn::CView<T>(normals.data(), nn::Shape{batch, n, 3});
  c.graph = &graph;
  c.text = net->text_encoder()->encode(prompts, mode, arena, record);
  return c;
}

template <class T>
nn::CView<T> CphoiFixture<T>::x_t_view() const {
  return nn::CView<T>(x_t.data(), nn::Shape{batch, cfg.pred_len, cfg.n_feats});
}

template <class T>
nn::CView<T> CphoiFixture<T>::prefix_view() const {
  return nn::CView<T>(prefix.data(), nn::Shape{batch, cfg.context_len, cfg.n_feats});
}

template struct CphoiFixture<float>;
template struct CphoiFixture<double>;

}  // namespace hoidini::test
