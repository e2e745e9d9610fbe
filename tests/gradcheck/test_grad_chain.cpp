// The DDIM chain's reverse mode (diffusion/chain_grad.h), what DNO differentiates: its forward is the
// sampler's result bit for bit, its two activation modes give bit-identical gradients, and a
// finite-difference check in double runs end to end from the noise z through a guided two-step
// chain, de-normalisation and feature decoding to a loss on the decoded joints, object and contacts.
#include <gtest/gtest.h>

#include <cstring>

#include "diffusion/chain_grad.h"
#include "repr/features.h"
#include "support/cphoi_fixture.h"
#include "support/generate_fixture.h"
#include "support/gradcheck.h"

namespace hoidini::test {
namespace {

using nn::Arena;
using nn::CView;
using nn::View;

template <class T>
struct ChainSetup {
  CphoiFixture<T> fx;
  Arena job, arena;
  nn::CphoiMemory<T> mem;
  std::unique_ptr<nn::GuidedDenoiser<T>> den;
  diffusion::Schedule schedule;
  std::vector<T> z;

  ChainSetup(int64_t diffusion_steps, uint64_t seed)
      : fx(1, seed, config(diffusion_steps)), schedule(diffusion::Schedule::cosine(diffusion_steps)) {
    fx.net->encode_condition(mem, fx.condition(job, {}, false), nn::MemoryRows::guided(1), {}, job, false);
    den = std::make_unique<nn::GuidedDenoiser<T>>(*fx.net, mem, 2.5);
    z = fx.x_t;
  }
  static nn::CphoiConfig config(int64_t steps) {
    nn::CphoiConfig c = tiny_generate_config();
    c.diffusion_steps = steps;
    return c;
  }
  nn::Shape shape() const { return {1, fx.cfg.pred_len, fx.cfg.n_feats}; }
};

template <class T>
bool same_bytes(const std::vector<T>& a, const std::vector<T>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), sizeof(T) * a.size()) == 0;
}

TEST(GradChain, ForwardIsTheSamplerAndBothModesGiveTheSameGradient) {
  ChainSetup<float> s(8, 5);
  const nn::Shape sh = s.shape();
  const int64_t n = sh.numel();
  std::vector<float> ref(n), cot(n);
  nn::Rng rng(9);
  for (auto& v : cot) v = static_cast<float>(rng.normal());
  diffusion::ddim_sample<float>(View<float>(ref.data(), sh), CView<float>(s.z.data(), sh), s.schedule,
                                diffusion::guided_denoise(*s.den, s.fx.prefix_view(), s.arena));
  std::vector<float> out[2], dz[2];
  const diffusion::ChainActivations modes[2] = {diffusion::ChainActivations::Store,
                                                diffusion::ChainActivations::Recompute};
  for (int m = 0; m < 2; ++m) {
    const size_t before = s.arena.bytes_in_use();
    {
      diffusion::DdimChain<float> chain(*s.den, s.fx.prefix_view(), s.schedule, modes[m], s.arena);
      out[m].resize(n);
      dz[m].resize(n);
      chain.forward(View<float>(out[m].data(), sh), CView<float>(s.z.data(), sh));
      chain.backward(View<float>(dz[m].data(), sh), CView<float>(cot.data(), sh));
    }
    EXPECT_EQ(s.arena.bytes_in_use(), before) << "the chain releases what it held";
    EXPECT_TRUE(same_bytes(out[m], ref)) << "mode " << m;
  }
  EXPECT_TRUE(same_bytes(dz[0], dz[1])) << "Store and Recompute";
  double norm = 0;
  for (float v : dz[0]) norm += double(v) * v;
  EXPECT_GT(norm, 0);
}

TEST(GradChain, NoiseToDecodedMotionMatchesFiniteDifferences) {
  ChainSetup<double> s(2, 6);
  const nn::Shape sh = s.shape();
  const int64_t n = sh.numel(), P = s.fx.cfg.pred_len, F = s.fx.cfg.n_feats;
  nn::Rng rng(11);
  // A normaliser that is not the identity, so de-normalisation is part of the chain rule.
  std::vector<double> mean(F), std(F);
  for (int64_t f = 0; f < F; ++f) mean[f] = 0.1 * rng.normal(), std[f] = rng.uniform(0.3, 1.2);
  std::vector<double> joints(P * body::kJoints * 3), obj(P * 3), contacts(P * body::kAnchors);
  std::vector<double> c_joints(joints.size()), c_obj(obj.size()), c_contacts(contacts.size());
  fill_normal(View<double>(c_joints.data(), {P, body::kJoints, 3}), rng);
  fill_normal(View<double>(c_obj.data(), {P, 3}), rng);
  fill_normal(View<double>(c_contacts.data(), {P, body::kAnchors}), rng);
  const repr::Motion<double> motion{{}, {}, View<double>(joints.data(), {P, body::kJoints, 3}), {},
                                    View<double>(obj.data(), {P, 3}),
                                    View<double>(contacts.data(), {P, body::kAnchors}), {}};
  const repr::Motion<const double> d_motion{{}, {}, CView<double>(c_joints.data(), {P, body::kJoints, 3}), {},
                                            CView<double>(c_obj.data(), {P, 3}),
                                            CView<double>(c_contacts.data(), {P, body::kAnchors}), {}};
  std::vector<double> out(n), feat(n);
  Arena scratch(1 << 20);
  diffusion::DdimChain<double> chain(*s.den, s.fx.prefix_view(), s.schedule,
                                     diffusion::ChainActivations::Recompute, s.arena);
  auto run = [&] {
    chain.forward(View<double>(out.data(), sh), CView<double>(s.z.data(), sh));
    for (int64_t i = 0; i < n; ++i) feat[i] = out[i] * std[i % F] + mean[i % F];
    repr::decode<double>(motion, CView<double>(feat.data(), {P, F}), {}, scratch);
    return dot(CView<double>(c_joints.data(), {static_cast<int64_t>(joints.size())}),
               CView<double>(joints.data(), {static_cast<int64_t>(joints.size())})) +
           dot(CView<double>(c_obj.data(), {P * 3}), CView<double>(obj.data(), {P * 3})) +
           dot(CView<double>(c_contacts.data(), {static_cast<int64_t>(contacts.size())}),
               CView<double>(contacts.data(), {static_cast<int64_t>(contacts.size())}));
  };
  run();
  std::vector<double> d_feat(n), d_out(n), d_z(n);
  repr::decode_backward<double>(View<double>(d_feat.data(), {P, F}), d_motion, CView<double>(feat.data(), {P, F}),
                                {}, scratch);
  for (int64_t i = 0; i < n; ++i) d_out[i] = d_feat[i] * std[i % F];
  chain.backward(View<double>(d_z.data(), sh), CView<double>(d_out.data(), sh));
  GradCheckOptions opt;
  opt.sampled_indices = 48;
  opt.atol = 1e-5;
  EXPECT_EQ(check_gradients(run, {{"z", View<double>(s.z.data(), sh), CView<double>(d_z.data(), sh)}}, opt), "");
}

}  // namespace
}  // namespace hoidini::test
