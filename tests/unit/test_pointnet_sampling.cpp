// Sampling of the PointNet++ encoder: FPS counts and order, radius grouping in scan order with its
// cap, the graph a seed draws, and the parameter layout (spec 5.7, 5.10).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "nn/pointnet2.h"
#include "nn/rng.h"

namespace hoidini::test {
namespace {

using nn::CView;

TEST(PointnetSampling, FpsCount) {
  EXPECT_EQ(nn::fps_count(512, 0.2), 103);
  EXPECT_EQ(nn::fps_count(103, 0.25), 26);
  EXPECT_EQ(nn::fps_count(20, 0.25), 5);  // an exact product stays put
  EXPECT_EQ(nn::fps_count(10, 0.5), 5);
  EXPECT_EQ(nn::fps_count(1, 0.2), 1);
  // float32(0.3) is slightly above 0.3, so torch-cluster takes 16 where ceil in double gives 15.
  EXPECT_EQ(nn::fps_count(50, 0.3), 16);
}

// Points on the x axis at the given coordinates.
std::vector<double> on_x_axis(const std::vector<double>& xs) {
  std::vector<double> p;
  for (double x : xs) p.insert(p.end(), {x, 0.0, 0.0});
  return p;
}

TEST(PointnetSampling, FarthestPointOrderWithTies) {
  // From x = 0 the farthest is 7; then 3 and 4 are both 3 away from the chosen set (9 squared) and
  // the lower index wins; then 1 and 4 tie again at distance 1.
  const std::vector<double> p = on_x_axis({0, 3, 1, 7, 4});
  const CView<double> v(p.data(), {5, 3});
  EXPECT_EQ(nn::farthest_point_sampling(v, 5, 0), (std::vector<int64_t>{0, 3, 1, 2, 4}));
  EXPECT_EQ(nn::farthest_point_sampling(v, 2, 3), (std::vector<int64_t>{3, 0}));

  // Unit square corners and its centre, in float: from the centre all corners tie.
  const std::vector<float> sq{0, 0, 0, 1, 0, 0, 0, 1, 0, 1, 1, 0, 0.5f, 0.5f, 0};
  const CView<float> s(sq.data(), {5, 3});
  EXPECT_EQ(nn::farthest_point_sampling(s, 5, 0), (std::vector<int64_t>{0, 3, 1, 2, 4}));
  EXPECT_EQ(nn::farthest_point_sampling(s, 3, 4), (std::vector<int64_t>{4, 0, 1}));
}

TEST(PointnetSampling, RadiusScanOrderAndCap) {
  // 100 points at a permutation of 0, 0.01, ..., 0.99 along x: all lie within r = 2 of the origin.
  std::vector<double> xs;
  for (int j = 0; j < 100; ++j) xs.push_back(0.01 * ((j * 37) % 100));
  const std::vector<double> src = on_x_axis(xs), centre{0, 0, 0};
  const CView<double> s(src.data(), {100, 3}), c(centre.data(), {1, 3});
  std::vector<int64_t> offsets, nbrs;
  nn::radius_neighbors(s, c, 2.0, 64, offsets, nbrs);
  // The first 64 in index order, not the 64 nearest.
  std::vector<int64_t> first64;
  for (int64_t j = 0; j < 64; ++j) first64.push_back(j);
  EXPECT_EQ(offsets, (std::vector<int64_t>{0, 64}));
  EXPECT_EQ(nbrs, first64);

  // A second call appends; strictly inside r: 0.5 away (r^2 exactly) is out, 0.49 in; the centre
  // itself (distance 0) is its own neighbour.
  const std::vector<double> near = on_x_axis({0.5, 0.2, -0.49, 0.51, 0.0}), at_origin{0, 0, 0};
  nn::radius_neighbors(CView<double>(near.data(), {5, 3}), CView<double>(at_origin.data(), {1, 3}), 0.5, 64,
                       offsets, nbrs);
  EXPECT_EQ(offsets, (std::vector<int64_t>{0, 64, 67}));
  EXPECT_EQ(std::vector<int64_t>(nbrs.begin() + 64, nbrs.end()), (std::vector<int64_t>{1, 2, 4}));
}

TEST(PointnetSampling, GraphFromSeed) {
  const nn::PointNetConfig cfg;
  nn::Rng rng(3);
  std::vector<float> pos;
  for (int i = 0; i < 2 * 512; ++i) {
    double u[3] = {rng.normal(), rng.normal(), rng.normal()};
    const double r = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    for (double x : u) pos.push_back(static_cast<float>(0.2 * x / r));
  }
  const CView<float> p(pos.data(), {2, 512, 3});
  const nn::PointNetGraph g = nn::build_pointnet_graph(p, cfg, 11);
  EXPECT_EQ(g.n1, 103);
  EXPECT_EQ(g.n2, 26);
  EXPECT_EQ(g.idx1.size(), 2u * 103);
  EXPECT_EQ(g.nbr1_offsets.size(), 2u * 103 + 1);
  EXPECT_EQ(g.nbr2_offsets.size(), 2u * 26 + 1);
  for (size_t c = 0; c + 1 < g.nbr1_offsets.size(); ++c) {
    const int64_t count = g.nbr1_offsets[c + 1] - g.nbr1_offsets[c];
    EXPECT_TRUE(count >= 1 && count <= cfg.max_neighbors) << count;
  }
  ASSERT_EQ(g.k1, 3);
  ASSERT_EQ(g.knn1.size(), 2u * 512 * 3);
  for (size_t t = 0; t < 2 * 512; ++t)
    EXPECT_NEAR(g.knn1_w[3 * t] + g.knn1_w[3 * t + 1] + g.knn1_w[3 * t + 2], 1.0, 1e-12);
  // The same seed draws the same starts.
  const nn::PointNetGraph again = nn::build_pointnet_graph(p, cfg, 11);
  EXPECT_EQ(again.idx1, g.idx1);
  EXPECT_EQ(again.nbr2, g.nbr2);
}

TEST(PointnetSampling, PaperParameterLayout) {
  nn::ParamLayout layout;
  nn::bind_pointnet(nn::Binder<float>(&layout), nn::PointNetConfig{});
  EXPECT_EQ(layout.trainable_size(), 1431296);  // spec 5.10, BatchNorm affine included
  const nn::ParamInfo* rv = layout.find("sa1_module.conv.local_nn.norms.0.module.running_var");
  ASSERT_NE(rv, nullptr);
  EXPECT_FALSE(rv->trainable);
  const nn::ParamInfo* last = layout.find("fp1_module.nn.lins.2.weight");
  ASSERT_NE(last, nullptr);
  EXPECT_EQ(last->shape, (nn::Shape{512, 128}));
  EXPECT_EQ(layout.find("fp1_module.nn.norms.2.module.weight"), nullptr);  // plain last layer
}

}  // namespace
}  // namespace hoidini::test
