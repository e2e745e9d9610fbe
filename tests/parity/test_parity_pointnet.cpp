// Parity of the PointNet++ object encoder with its PyTorch twin (tests/reference/twin_pointnet.py):
// the sampling from the twin's FPS starts must reproduce its indices exactly; then the output, the
// normals' gradient, every parameter gradient and (training) the updated running statistics.
//
// Precision: float32 on both sides, except the gradients of the paper-size training case. There the
// forward error of float32 (~1e-4 of the largest activation after the train-mode BatchNorms of FP1)
// flips the ReLU mask of a few of the ~130k entries near zero, each flip moving a gradient entry by
// O(1) of its scale: torch float32 and torch float64 themselves differ by up to 5% there. That case
// compares its gradients in float64 on both sides, and its float32 forward separately.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>

#include "nn/pointnet2.h"
#include "support/parity.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

nn::PointNetConfig read_config(const nn::SafeTensorsFile& f) {
  nn::PointNetConfig cfg;
  cfg.sa1 = read_ints(f, "config.sa1");
  cfg.sa2 = read_ints(f, "config.sa2");
  cfg.sa3 = read_ints(f, "config.sa3");
  cfg.fp3 = read_ints(f, "config.fp3");
  cfg.fp2 = read_ints(f, "config.fp2");
  cfg.fp1 = read_ints(f, "config.fp1");
  cfg.out_dim = read_ints(f, "config.out_dim")[0];
  cfg.max_neighbors = read_ints(f, "config.max_neighbors")[0];
  cfg.fp_k = read_ints(f, "config.fp_k")[0];
  cfg.sa1_ratio = f.values<double>("config.sa1_ratio")[0];
  cfg.sa1_radius = f.values<double>("config.sa1_radius")[0];
  cfg.sa2_ratio = f.values<double>("config.sa2_ratio")[0];
  cfg.sa2_radius = f.values<double>("config.sa2_radius")[0];
  return cfg;
}

template <class T>
std::vector<float> to_float(nn::CView<T> v) {
  return std::vector<float>(v.begin(), v.end());
}
template <class T>
void expect_close(const nn::SafeTensorsFile& f, const std::string& name, nn::CView<T> ours, double tol) {
  const std::vector<float> o = to_float(ours);
  expect_match(f, name, o.data(), static_cast<int64_t>(o.size()), tol);
}

double max_abs(const std::vector<float>& v) {
  double m = 0;
  for (float x : v) m = std::max(m, static_cast<double>(std::abs(x)));
  return m;
}

// In training every Linear bias but FP1's last shifts the input of a BatchNorm by a constant per
// channel (max pooling and kNN interpolation, whose weights sum to 1, carry the shift through), so
// its exact gradient is 0 and both sides hold rounding noise. Such a bias is checked to be ~0 next
// to its own weight's gradient, on both sides, instead of relative to the noise.
bool zero_in_training(const std::string& name, const nn::PointNetConfig& cfg) {
  const std::string last = "fp1_module.nn.lins." + std::to_string(cfg.fp1.size()) + ".bias";
  return name.find(".lins.") != std::string::npos && name.ends_with(".bias") && name != last;
}

template <class T>
void expect_zero_bias_grad(const nn::SafeTensorsFile& f, const std::string& name, nn::CView<T> ours,
                           nn::CView<T> ours_weight, double tol) {
  const std::string weight = name.substr(0, name.size() - 4) + "weight";
  const double o = max_abs(to_float(ours)), ow = max_abs(to_float(ours_weight));
  const double r = max_abs(f.values<float>("grad." + name)), rw = max_abs(f.values<float>("grad." + weight));
  EXPECT_LE(o, tol * ow) << name << ": ours is not ~0 next to the weight gradient";
  EXPECT_LE(r, tol * rw) << name << ": torch's is not ~0 next to the weight gradient";
  std::printf("  %-48s zero: max|ours| %.3g, max|torch| %.3g (weight gradient %.3g)\n",
              ("grad." + name).c_str(), o, r, rw);
}

template <class T>
struct Model {
  nn::ParamStore<T> params;
  nn::GradStore<T> grads;
  nn::PointNetW<T> w, dw;
  static nn::ParamLayout layout(const nn::PointNetConfig& cfg) {
    nn::ParamLayout l;
    nn::bind_pointnet(nn::Binder<T>(&l), cfg);
    return l;
  }
  Model(const nn::SafeTensorsFile& f, const nn::PointNetConfig& cfg)
      : params(layout(cfg)),
        grads(params.layout()),
        w(nn::bind_pointnet(nn::Binder<T>(&params), cfg)),
        dw(nn::bind_pointnet(nn::Binder<T>(&grads), cfg)) {
    nn::load_params(f, params, {}, "param.");
  }
};

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

struct Case {
  std::string config;
  bool training = false;
  double tol = 1e-4;
  bool check_grads = true;
  bool time_it = false;
};

template <class T>
void pointnet_case(const Case& c) {
  std::vector<std::string> args{"--config", c.config, "--dtype", sizeof(T) == 4 ? "float32" : "float64"};
  if (c.training) args.push_back("--train");
  auto f = run_twin(
      "twin_pointnet.py", args,
      "pointnet_" + c.config + (c.training ? "_train_" : "_eval_") + (sizeof(T) == 4 ? "f32" : "f64"));
  const nn::PointNetConfig cfg = read_config(f);
  Model<T> m(f, cfg);
  const nn::Shape shape{f.get("input.pos").shape[0], f.get("input.pos").shape[1], 3};
  std::vector<T> pos = f.values<T>("input.pos"), normals = f.values<T>("input.normals");
  const nn::CView<T> pos_v(pos.data(), shape), normals_v(normals.data(), shape);
  const int64_t batch = shape[0], n = shape[1];

  const nn::PointNetGraph g =
      nn::build_pointnet_graph<T>(pos_v, cfg, read_ints(f, "graph.starts1"), read_ints(f, "graph.starts2"));
  ASSERT_EQ(g.idx1, read_ints(f, "graph.idx1"));
  ASSERT_EQ(g.idx2, read_ints(f, "graph.idx2"));
  ASSERT_EQ(g.nbr1_offsets, read_ints(f, "graph.nbr1_offsets"));
  ASSERT_EQ(g.nbr1, read_ints(f, "graph.nbr1"));
  ASSERT_EQ(g.nbr2_offsets, read_ints(f, "graph.nbr2_offsets"));
  ASSERT_EQ(g.nbr2, read_ints(f, "graph.nbr2"));
  ASSERT_EQ(g.knn2, read_ints(f, "graph.knn2"));
  ASSERT_EQ(g.knn1, read_ints(f, "graph.knn1"));

  nn::Arena arena, scratch;
  nn::PointNetTape<T> tape;
  std::vector<T> out(batch * n * cfg.out_dim), dn(batch * n * 3);
  const nn::View<T> out_v(out.data(), {batch, n, cfg.out_dim}), dn_v(dn.data(), shape);
  const nn::RunMode mode{c.training};
  nn::pointnet_forward<T>(out_v, pos_v, normals_v, g, m.w, cfg, mode, arena, &tape);
  expect_close<T>(f, "output.out", out_v, c.tol);
  const auto& entries = m.params.layout().entries();
  if (c.training)
    for (size_t i = 0; i < entries.size(); ++i)
      if (!entries[i].trainable) expect_close<T>(f, "after." + entries[i].name, m.params.at(i), c.tol);
  if (!c.check_grads) return;

  const std::vector<T> dout = f.values<T>("cotangent.out");
  nn::pointnet_backward<T>(dn_v, &m.dw, nn::CView<T>(dout.data(), out_v.shape), g, m.w, cfg, tape, scratch);
  expect_close<T>(f, "grad.input.normals", dn_v, c.tol);
  for (size_t i = 0; i < entries.size(); ++i) {
    if (!entries[i].trainable) continue;
    const std::string& name = entries[i].name;
    if (c.training && zero_in_training(name, cfg))
      expect_zero_bias_grad<T>(f, name, m.grads.at(i),
                               m.grads.get(name.substr(0, name.size() - 4) + "weight"), c.tol);
    else
      expect_close<T>(f, "grad." + name, m.grads.at(i), c.tol);
  }

  if (!c.time_it) return;
  // Steady state: the arenas already hold their blocks.
  double fwd = 1e30, fwd_tape = 1e30, bwd = 1e30;
  for (int rep = 0; rep < 5; ++rep) {
    arena.clear();
    auto t0 = std::chrono::steady_clock::now();
    nn::pointnet_forward<T>(out_v, pos_v, normals_v, g, m.w, cfg, mode, arena, nullptr);
    fwd = std::min(fwd, ms_since(t0));
    t0 = std::chrono::steady_clock::now();
    nn::pointnet_forward<T>(out_v, pos_v, normals_v, g, m.w, cfg, mode, arena, &tape);
    fwd_tape = std::min(fwd_tape, ms_since(t0));
    t0 = std::chrono::steady_clock::now();
    nn::pointnet_backward<T>(dn_v, &m.dw, nn::CView<T>(dout.data(), out_v.shape), g, m.w, cfg, tape, scratch);
    bwd = std::min(bwd, ms_since(t0));
  }
  std::printf(
      "  %lld x %lld points, %zu + %zu edges: forward %.1f ms (with tape %.1f ms), backward %.1f ms\n",
      static_cast<long long>(batch), static_cast<long long>(n), g.nbr1.size(), g.nbr2.size(), fwd, fwd_tape,
      bwd);
}

TEST(ParityPointnet, SmallTrain) {
  pointnet_case<float>({"small", true, 1e-4});
}
TEST(ParityPointnet, SmallEval) {
  pointnet_case<float>({"small", false, 1e-4});
}
TEST(ParityPointnet, PaperEval) {
  pointnet_case<float>({"paper", false, 5e-4, true, true});
}
TEST(ParityPointnet, PaperTrainForward) {
  pointnet_case<float>({"paper", true, 5e-4, false});
}
TEST(ParityPointnet, PaperTrainDouble) {
  pointnet_case<double>({"paper", true, 5e-4});
}

}  // namespace
}  // namespace hoidini::test
