// Finite-difference check of the PointNet++ encoder's backward in double, with respect to the input
// normals and every trainable parameter, in training (batch statistics) and evaluation mode. The
// sampling graph is built once: indices are constants of the function under test.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "nn/pointnet2.h"
#include "support/gradcheck.h"

namespace hoidini::test {
namespace {

using nn::View;

nn::PointNetConfig small_config() {
  nn::PointNetConfig cfg;
  cfg.out_dim = 7;
  cfg.sa1 = {8, 8, 12};
  cfg.sa2 = {12, 12, 16};
  cfg.sa3 = {16, 16, 20};
  cfg.fp3 = {16, 12};
  cfg.fp2 = {12, 10};
  cfg.fp1 = {10, 10};
  cfg.sa1_ratio = 0.5;  // 24 -> 12 -> 6 points per cloud
  cfg.sa2_ratio = 0.5;
  cfg.max_neighbors = 8;  // below the typical neighbourhood size, so the cap is exercised
  return cfg;
}

struct Fixture {
  static constexpr int64_t kBatch = 2, kPoints = 24;
  nn::PointNetConfig cfg = small_config();
  nn::ParamStore<double> params, grads;
  nn::PointNetW<double> w, dw;
  std::vector<double> pos, normals, cot;
  nn::PointNetGraph graph;

  static nn::ParamLayout layout(const nn::PointNetConfig& cfg) {
    nn::ParamLayout l;
    nn::bind_pointnet(nn::Binder<double>(&l), cfg);
    return l;
  }

  explicit Fixture(uint64_t seed)
      : params(layout(cfg)),
        grads(params.layout()),
        w(nn::bind_pointnet(nn::Binder<double>(&params), cfg)),
        dw(nn::bind_pointnet(nn::Binder<double>(&grads), cfg)) {
    nn::Rng rng(seed);
    const auto& entries = params.layout().entries();
    for (size_t i = 0; i < entries.size(); ++i) {
      const std::string& n = entries[i].name;
      View<double> v = params.at(i);
      if (n.ends_with("running_var")) {
        for (auto& x : v) x = rng.uniform(0.5, 1.5);
      } else if (n.find(".norms.") != std::string::npos && n.ends_with(".weight")) {
        for (auto& x : v) x = 1.0 + 0.2 * rng.normal();
      } else if (entries[i].shape.rank == 2) {
        fill_normal(v, rng, 1.0 / std::sqrt(static_cast<double>(entries[i].shape[1])));
      } else {
        fill_normal(v, rng, 0.2);
      }
    }
    // Two ellipsoid surfaces of different sizes with their unit normals.
    for (int64_t b = 0; b < kBatch; ++b) {
      const double axes[3] = {0.25 * (1 + b), 0.2 * (1 + b), 0.15 * (1 + b)};
      for (int64_t i = 0; i < kPoints; ++i) {
        double u[3] = {rng.normal(), rng.normal(), rng.normal()}, nrm[3], len = 0, nlen = 0;
        for (double x : u) len += x * x;
        for (int d = 0; d < 3; ++d) {
          const double p = axes[d] * u[d] / std::sqrt(len);
          pos.push_back(p);
          nrm[d] = p / (axes[d] * axes[d]);
          nlen += nrm[d] * nrm[d];
        }
        for (double x : nrm) normals.push_back(x / std::sqrt(nlen));
      }
    }
    cot.resize(kBatch * kPoints * cfg.out_dim);
    fill_normal(View<double>(cot.data(), {static_cast<int64_t>(cot.size())}), rng);
    graph = nn::build_pointnet_graph(pos_view(), cfg, seed);
  }

  nn::CView<double> pos_view() const { return {pos.data(), {kBatch, kPoints, 3}}; }
  View<double> normals_view() { return {normals.data(), {kBatch, kPoints, 3}}; }
  nn::Shape out_shape() const { return {kBatch, kPoints, cfg.out_dim}; }
};

void check_pointnet(bool training, uint64_t seed) {
  Fixture fx(seed);
  const nn::RunMode mode{training};
  nn::Arena arena, tape_arena, scratch;
  const nn::CView<double> cot(fx.cot.data(), fx.out_shape());

  // Analytic gradients.
  nn::PointNetTape<double> tape;
  View<double> out = tape_arena.alloc<double>(fx.out_shape());
  nn::pointnet_forward<double>(out, fx.pos_view(), fx.normals_view(), fx.graph, fx.w, fx.cfg, mode,
                               tape_arena, &tape);
  std::vector<double> dn(fx.normals.size());
  const View<double> dn_v(dn.data(), {Fixture::kBatch, Fixture::kPoints, 3});
  nn::pointnet_backward<double>(dn_v, &fx.dw, cot, fx.graph, fx.w, fx.cfg, tape, scratch);

  // Input-only and parameter-only backward passes agree with the full one.
  std::vector<double> dn_only(dn.size());
  nn::pointnet_backward<double>(View<double>(dn_only.data(), dn_v.shape), nullptr, cot, fx.graph, fx.w,
                                fx.cfg, tape, scratch);
  EXPECT_EQ(dn_only, dn);
  nn::ParamStore<double> grads_only(fx.params.layout());
  grads_only.zero();
  const nn::PointNetW<double> dw_only = nn::bind_pointnet(nn::Binder<double>(&grads_only), fx.cfg);
  nn::pointnet_backward<double>(View<double>(), &dw_only, cot, fx.graph, fx.w, fx.cfg, tape, scratch);
  EXPECT_EQ(std::vector<double>(grads_only.data(), grads_only.data() + grads_only.size()),
            std::vector<double>(fx.grads.data(), fx.grads.data() + fx.grads.size()));

  // Training-mode forwards also update the running statistics, which the training output ignores.
  auto loss = [&] {
    nn::ArenaScope scope(arena);
    View<double> y = arena.alloc<double>(fx.out_shape());
    nn::pointnet_forward<double>(y, fx.pos_view(), fx.normals_view(), fx.graph, fx.w, fx.cfg, mode, arena,
                                 nullptr);
    return dot(cot, y);
  };
  std::vector<GradInput> inputs{{"normals", fx.normals_view(), dn_v}};
  const auto& entries = fx.params.layout().entries();
  for (size_t i = 0; i < entries.size(); ++i)
    if (entries[i].trainable) inputs.push_back({entries[i].name, fx.params.at(i), fx.grads.at(i)});
  EXPECT_EQ(check_gradients(loss, inputs), "");
}

TEST(GradPointnet, Train) {
  check_pointnet(true, 5);
}
TEST(GradPointnet, Eval) {
  check_pointnet(false, 5);
}

}  // namespace
}  // namespace hoidini::test
