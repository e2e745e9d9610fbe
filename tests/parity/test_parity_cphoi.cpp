// Parity of the whole CPHOI denoiser with its PyTorch twin (tests/reference/twin_cphoi.py): a
// classifier-free-guided call on two samples (cond and uncond batched), its output, the gradient
// to x_t and the gradient of every parameter (through the memory, PointNet++ and, in the small
// config, the compact text encoder). Small config: compact text; paper config: 8 x 512 with
// DistilBERT-sized external text features.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "nn/guided_denoiser.h"
#include "support/parity.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

using nn::Arena;
using nn::CView;
using nn::View;

std::vector<std::string> split_lines(const std::string& s) {
  std::vector<std::string> out;
  size_t a = 0;
  for (size_t b; (b = s.find('\n', a)) != std::string::npos; a = b + 1) out.push_back(s.substr(a, b - a));
  out.push_back(s.substr(a));
  return out;
}

void check_cphoi(const std::string& config, double tol, bool single_timestep) {
  auto f = run_twin("twin_cphoi.py", {"--config", config}, "cphoi_" + config);
  nn::CphoiConfig cfg = nn::CphoiConfig::from_json(f.metadata().at("config"));
  if (cfg.text_encoder == "compact")
    for (const auto& w : nlohmann::json::parse(f.metadata().at("vocab"))) cfg.compact_text.vocab.push_back(w);
  const double scale = std::stod(f.metadata().at("guidance"));
  nn::ParamStore<float> params = load_twin_params(f, nn::cphoi_layout(cfg));
  nn::GradStore<float> grads(params.layout());
  nn::Cphoi<float> net(cfg, params, &grads);

  Tensor x_t = read_tensor(f, "input.x_t"), prefix = read_tensor(f, "input.prefix");
  Tensor tfm = read_tensor(f, "input.tfm"), pos = read_tensor(f, "input.points"),
         nrm = read_tensor(f, "input.normals");
  const auto t = read_ints(f, "input.t");
  const int64_t B = x_t.shape[0], P = cfg.pred_len, F = cfg.n_feats;
  const nn::PointNetGraph graph = nn::build_pointnet_graph<float>(
      pos.cview(), cfg.pointnet, read_ints(f, "graph.starts1"), read_ints(f, "graph.starts2"));

  Arena arena;
  nn::CphoiCondition<float> cond{tfm.cview(), pos.cview(), nrm.cview(), &graph, {}};
  Tensor text;
  if (cfg.text_encoder == "compact") {
    cond.text = net.text_encoder()->encode(split_lines(f.metadata().at("prompts")), {}, arena, true);
  } else {
    text = read_tensor(f, "input.text");
    cond.text.tokens = text.view();
    cond.text.pad = read_mask(f, "input.text_pad");
    cond.text.batch = B;
    cond.text.len = text.shape[1];
  }
  nn::CphoiMemory<float> mem;
  net.encode_condition(mem, cond, nn::MemoryRows::guided(B), {}, arena, true);

  // Both guidance passes as one batch of 2B rows (each sample read twice), with a tape for the backward.
  const int64_t n = B * P * F;
  std::vector<float> out2(2 * n), x0(n), d_out2(2 * n), d_xt(n);
  std::vector<int64_t> t2(t);
  t2.insert(t2.end(), t.begin(), t.end());
  nn::CphoiTape<float> tape;
  net.forward(View<float>(out2.data(), {2 * B, P, F}), x_t.cview(), prefix.cview(), t2.data(), mem, {}, arena,
              &tape);
  for (int64_t i = 0; i < n; ++i) x0[i] = out2[n + i] + float(scale) * (out2[i] - out2[n + i]);
  expect_match(f, "output.x0", x0.data(), n, tol);

  const Tensor cot = read_tensor(f, "cotangent.x0");
  for (int64_t i = 0; i < n; ++i) {
    d_out2[i] = float(scale) * cot.data[i];
    d_out2[n + i] = (1.f - float(scale)) * cot.data[i];
  }
  net.backward(View<float>(d_xt.data(), {B, P, F}), CView<float>(d_out2.data(), {2 * B, P, F}), mem, tape,
               true, arena);
  net.backward_condition(mem, arena);
  expect_match(f, "grad.input.x_t", d_xt.data(), n, tol);
  expect_param_grads_match(f, grads, tol);

  // DNO's entry point, on fixtures that use one timestep for the batch as sampling does.
  if (!single_timestep) return;
  ASSERT_EQ(t[0], t[1]);
  const nn::GuidedDenoiser<float> den(net, mem, scale);
  std::vector<float> g_x0(n), g_dxt(n);
  nn::CphoiTape<float> g_tape;
  den.forward(View<float>(g_x0.data(), {B, P, F}), x_t.cview(), prefix.cview(), t[0], arena, &g_tape);
  den.backward(View<float>(g_dxt.data(), {B, P, F}), cot.cview(), g_tape, arena);
  expect_match(f, "output.x0", g_x0.data(), n, tol);
  expect_match(f, "grad.input.x_t", g_dxt.data(), n, tol);
}

TEST(ParityCphoi, SmallConfigCompactText) {
  check_cphoi("small", 1e-4, false);
}
TEST(ParityCphoi, PaperConfigThroughGuidedDenoiser) {
  check_cphoi("paper", 5e-4, true);
}

}  // namespace
}  // namespace hoidini::test
