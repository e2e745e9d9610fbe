// Finite-difference checks (double) of the whole CPHOI denoiser: the DNO path (classifier-free
// guided call, gradient to x_t only) and the training path (gradients to every parameter,
// through the memory, PointNet++ and the compact text encoder, with dropout and BatchNorm in
// training mode and text dropout on one row).
#include <gtest/gtest.h>

#include <cstring>

#include "nn/guided_denoiser.h"
#include "support/cphoi_fixture.h"
#include "support/gradcheck.h"

namespace hoidini::test {
namespace {

using nn::Arena;
using nn::View;

TEST(GradCphoi, GuidedCallToNoise) {
  CphoiFixture<double> fx(2, 3);
  const auto& c = fx.cfg;
  const int64_t n = fx.batch * c.pred_len * c.n_feats;
  nn::Rng rng(4);
  std::vector<double> cot(n), x0(n), dx(n);
  for (auto& v : cot) v = rng.normal();
  Arena job, arena;
  nn::CphoiMemory<double> mem;
  fx.net->encode_condition(mem, fx.condition(job, {}, false), nn::MemoryRows::guided(fx.batch), {}, job,
                           false);
  const nn::GuidedDenoiser<double> den(*fx.net, mem, 2.5);
  View<double> x0v(x0.data(), {fx.batch, c.pred_len, c.n_feats});
  View<double> xt(fx.x_t.data(), {fx.batch, c.pred_len, c.n_feats});
  auto loss = [&] {
    den.forward(x0v, xt, fx.prefix_view(), 5, arena, nullptr);
    return dot(nn::CView<double>(cot.data(), x0v.shape), x0v);
  };
  {
    nn::ArenaScope scope(arena);
    nn::CphoiTape<double> tape;
    den.forward(x0v, xt, fx.prefix_view(), 5, arena, &tape);
    den.backward(View<double>(dx.data(), x0v.shape), nn::CView<double>(cot.data(), x0v.shape), tape, arena);
  }
  EXPECT_EQ(check_gradients(loss, {{"x_t", xt, nn::CView<double>(dx.data(), xt.shape)}}), "");
}

// One training-mode evaluation: condition encoding, a plain call over rows with text dropout,
// and (optionally) the backward of everything into fx.grads and dx.
double training_loss(CphoiFixture<double>& fx, const std::vector<double>& cot, std::vector<double>* dx) {
  const auto& c = fx.cfg;
  const nn::RunMode mode{true, 12345};
  Arena arena;
  nn::CphoiMemory<double> mem;
  const auto rows = nn::MemoryRows::text_dropout({0, 1});
  fx.net->encode_condition(mem, fx.condition(arena, mode.sub(1), true), rows, mode.sub(2), arena, true);
  const std::vector<int64_t> t = {2, 7};
  std::vector<double> x0(cot.size());
  View<double> x0v(x0.data(), {fx.batch, c.pred_len, c.n_feats});
  nn::CphoiTape<double> tape;
  fx.net->forward(x0v, fx.x_t_view(), fx.prefix_view(), t.data(), mem, mode.sub(3), arena, &tape);
  const double l = dot(nn::CView<double>(cot.data(), x0v.shape), x0v);
  if (dx) {
    fx.net->backward(View<double>(dx->data(), x0v.shape), nn::CView<double>(cot.data(), x0v.shape), mem, tape,
                     true, arena);
    fx.net->backward_condition(mem, arena);
  }
  return l;
}

TEST(GradCphoi, TrainingPathToEveryParameter) {
  CphoiFixture<double> fx(2, 5);
  const int64_t n = fx.batch * fx.cfg.pred_len * fx.cfg.n_feats;
  nn::Rng rng(6);
  std::vector<double> cot(n), dx(n);
  for (auto& v : cot) v = rng.normal();
  fx.grads.zero();
  training_loss(fx, cot, &dx);
  std::vector<GradInput> inputs;
  const auto& entries = fx.params.layout().entries();
  for (size_t i = 0; i < entries.size(); ++i)
    if (entries[i].trainable) inputs.push_back({entries[i].name, fx.params.at(i), fx.grads.at(i)});
  inputs.push_back({"x_t", View<double>(fx.x_t.data(), {fx.batch, fx.cfg.pred_len, fx.cfg.n_feats}),
                    nn::CView<double>(dx.data(), {n})});
  GradCheckOptions opt;
  // About 150 tensors: small ones element by element, the others at sampled indices, plus joint
  // random directions over all of them.
  opt.full_check_limit = 48;
  opt.sampled_indices = 8;
  opt.directions = 4;
  EXPECT_EQ(check_gradients([&] { return training_loss(fx, cot, nullptr); }, inputs, opt), "");
}

TEST(GradCphoi, InputOnlyBackwardEqualsFullBackward) {
  CphoiFixture<double> fx(2, 8);
  const auto& c = fx.cfg;
  const int64_t n = fx.batch * c.pred_len * c.n_feats;
  nn::Rng rng(9);
  std::vector<double> cot(n), x0(n), dx_full(n), dx_only(n);
  for (auto& v : cot) v = rng.normal();
  Arena arena;
  nn::CphoiMemory<double> mem;
  fx.net->encode_condition(mem, fx.condition(arena, {}, true), nn::MemoryRows::plain(fx.batch), {}, arena,
                           true);
  const std::vector<int64_t> t = {1, 4};
  View<double> x0v(x0.data(), {fx.batch, c.pred_len, c.n_feats});
  nn::CphoiTape<double> tape;
  fx.net->forward(x0v, fx.x_t_view(), fx.prefix_view(), t.data(), mem, {}, arena, &tape);
  nn::CView<double> cv(cot.data(), x0v.shape);
  fx.net->backward(View<double>(dx_only.data(), x0v.shape), cv, mem, tape, false, arena);
  fx.net->backward(View<double>(dx_full.data(), x0v.shape), cv, mem, tape, true, arena);
  EXPECT_EQ(std::memcmp(dx_only.data(), dx_full.data(), sizeof(double) * n), 0);
}

}  // namespace
}  // namespace hoidini::test
