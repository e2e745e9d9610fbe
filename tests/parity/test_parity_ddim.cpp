// Parity of the DDIM chain (spec 6.3) with its PyTorch twin (tests/reference/twin_ddim.py): the
// reference's cosine schedule, and the 8 guided steps over the small-config CphoiTwin from the same
// z, prefix and condition; x0_hat of the chain must match.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "diffusion/sampler.h"
#include "support/parity.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

using nn::View;

std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> out;
  size_t a = 0;
  for (size_t b; (b = s.find('\n', a)) != std::string::npos; a = b + 1) out.push_back(s.substr(a, b - a));
  out.push_back(s.substr(a));
  return out;
}

TEST(ParityDdim, GuidedChainSmallConfig) {
  auto f = run_twin("twin_ddim.py", {}, "ddim_small");
  nn::CphoiConfig cfg = nn::CphoiConfig::from_json(f.metadata().at("config"));
  for (const auto& w : nlohmann::json::parse(f.metadata().at("vocab"))) cfg.compact_text.vocab.push_back(w);
  const double scale = std::stod(f.metadata().at("guidance"));
  nn::ParamStore<float> params = load_twin_params(f, nn::cphoi_layout(cfg));
  nn::Cphoi<float> net(cfg, params);

  const diffusion::Schedule schedule = diffusion::Schedule::cosine(cfg.diffusion_steps);
  const Tensor ab = read_tensor(f, "schedule.alpha_bar");
  ASSERT_EQ(ab.data.size(), schedule.alpha_bar().size());
  for (size_t t = 0; t < ab.data.size(); ++t) EXPECT_NEAR(schedule.alpha_bar()[t], ab.data[t], 1e-7) << t;

  Tensor z = read_tensor(f, "input.z"), prefix = read_tensor(f, "input.prefix"),
         tfm = read_tensor(f, "input.tfm");
  Tensor pos = read_tensor(f, "input.points"), nrm = read_tensor(f, "input.normals");
  const int64_t B = z.shape[0];
  const nn::PointNetGraph graph = nn::build_pointnet_graph<float>(
      pos.cview(), cfg.pointnet, read_ints(f, "graph.starts1"), read_ints(f, "graph.starts2"));
  nn::Arena arena, scratch;
  nn::CphoiCondition<float> cond{tfm.cview(), pos.cview(), nrm.cview(), &graph, {}};
  cond.text = net.text_encoder()->encode(lines(f.metadata().at("prompts")), {}, arena, false);
  nn::CphoiMemory<float> mem;
  net.encode_condition(mem, cond, nn::MemoryRows::guided(B), {}, arena, false);
  const nn::GuidedDenoiser<float> den(net, mem, scale);

  Tensor out = zeros_like(z);
  int64_t calls = 0;
  const diffusion::Denoise<float> inner = diffusion::guided_denoise<float>(den, prefix.cview(), scratch);
  diffusion::ddim_sample<float>(out.view(), z.cview(), schedule,
                                [&](View<float> x0, nn::CView<float> x_t, int64_t t) {
                                  EXPECT_EQ(t, cfg.diffusion_steps - 1 - calls) << "timesteps run T-1 .. 0";
                                  ++calls;
                                  inner(x0, x_t, t);
                                });
  EXPECT_EQ(calls, cfg.diffusion_steps);
  expect_match(f, "output.x0", out.cview(), 1e-4);
}

}  // namespace
}  // namespace hoidini::test
