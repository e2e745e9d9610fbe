// Finite-difference checks of the compact text encoder's parameter gradients in double, in eval
// mode and in training mode with dropout (the masks are counter-based on the run mode's key, so
// every forward re-run draws the same ones), plus the encode/backward contract.
#include <gtest/gtest.h>

#include <cstring>

#include "nn/text_encoder.h"
#include "support/gradcheck.h"

namespace hoidini::test {
namespace {

using nn::Arena;
using nn::View;

const std::vector<std::string> kPrompts = {"A person lifts the box.", "Walk!",
                                           "the person drinks from a mug, slowly"};

nn::CompactTextConfig config(double dropout) {
  const std::vector<std::string> corpus = {"a person lifts the box", "the person drinks from a mug.",
                                           "walk!"};
  // max_len 7 truncates the third prompt; the second is padded.
  return {.vocab = nn::WordTokenizer::build_vocab(corpus, 100),
          .dim = 8,
          .layers = 2,
          .heads = 2,
          .ff = 12,
          .max_len = 7,
          .dropout = dropout};
}

nn::ParamLayout layout_of(const nn::CompactTextConfig& cfg) {
  nn::ParamLayout l;
  nn::bind_compact_text(nn::Binder<double>(&l), cfg);
  return l;
}

// An encoder over random parameters (LayerNorm weights near 1) with a zeroed gradient store.
struct Fixture {
  nn::CompactTextConfig cfg;
  nn::ParamStore<double> params;
  nn::GradStore<double> grads;
  nn::CompactTextW<double> w, dw;
  nn::CompactTextEncoder<double> enc;

  explicit Fixture(double dropout, bool train = true)
      : cfg(config(dropout)),
        params(layout_of(cfg)),
        grads(params.layout()),
        w(nn::bind_compact_text(nn::Binder<double>(&params), cfg)),
        dw(nn::bind_compact_text(nn::Binder<double>(&grads), cfg)),
        enc(cfg, w, train ? &dw : nullptr) {
    nn::Rng rng(3);
    const auto& entries = params.layout().entries();
    for (size_t i = 0; i < entries.size(); ++i) {
      const std::string& n = entries[i].name;
      const bool norm_weight = n.ends_with(".weight") && (n.find("LayerNorm") != std::string::npos ||
                                                          n.find(".norm") != std::string::npos);
      fill_normal(params.at(i), rng, norm_weight ? 0.1 : 0.4);
      if (norm_weight)
        for (double& x : params.at(i)) x += 1.0;
    }
    grads.zero();
  }
};

void check_mode(double dropout, const nn::RunMode& mode) {
  Fixture fx(dropout);
  Arena arena, scratch;
  const auto e = fx.enc.encode(kPrompts, mode, arena, /*record=*/true);
  ASSERT_EQ(e.len, 7);
  std::vector<double> r(e.tokens.numel());
  nn::Rng rng(11);
  // Every position, padded ones included: the loss sees them, so the gradient must account for them.
  View<double> rv(r.data(), e.tokens.shape);
  fill_normal(rv, rng);
  fx.enc.backward(rv, e, scratch);

  auto loss = [&] {
    nn::ArenaScope scope(arena);
    return dot(rv, fx.enc.encode(kPrompts, mode, arena, /*record=*/false).tokens);
  };
  std::vector<GradInput> inputs;
  const auto& entries = fx.params.layout().entries();
  for (size_t i = 0; i < entries.size(); ++i)
    inputs.push_back({entries[i].name, fx.params.at(i), fx.grads.at(i)});
  EXPECT_EQ(check_gradients(loss, inputs), "");
}

TEST(GradText, EvalMode) {
  check_mode(0.1, nn::RunMode{false, 0});
}
TEST(GradText, TrainingWithDropout) {
  check_mode(0.3, nn::RunMode{true, 42});
}

// Dropout is on in training: outputs differ from eval and the same key reproduces them; an
// unrecorded encode leaves only its output in the arena.
TEST(GradText, EncodeContract) {
  Fixture fx(0.3);
  Arena arena;
  const auto a = fx.enc.encode(kPrompts, nn::RunMode{true, 5}, arena, true);
  const auto after_recorded = arena.bytes_in_use();
  const auto b = fx.enc.encode(kPrompts, nn::RunMode{true, 5}, arena, false);
  const size_t out_bytes = sizeof(double) * b.tokens.numel();
  EXPECT_GE(arena.bytes_in_use() - after_recorded, out_bytes);
  EXPECT_LT(arena.bytes_in_use() - after_recorded, out_bytes + 64);  // the arena's alignment
  EXPECT_EQ(std::memcmp(a.tokens.data, b.tokens.data, sizeof(double) * a.tokens.numel()), 0);
  const auto c = fx.enc.encode(kPrompts, nn::RunMode{false, 5}, arena, false);
  EXPECT_NE(std::memcmp(a.tokens.data, c.tokens.data, sizeof(double) * a.tokens.numel()), 0);
  EXPECT_EQ(a.pad, (std::vector<uint8_t>{0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0}));
}

TEST(GradText, BackwardNeedsARecordedEncode) {
  Fixture fx(0.0);
  Arena arena, scratch;
  const auto e = fx.enc.encode(kPrompts, nn::RunMode{}, arena, false);
  std::vector<double> g(e.tokens.numel(), 1.0);
  EXPECT_THROW(fx.enc.backward(nn::CView<double>(g.data(), e.tokens.shape), e, scratch), Error);
  // A recording belongs to the encoder that made it.
  Fixture other(0.0);
  const auto r = other.enc.encode(kPrompts, nn::RunMode{}, arena, true);
  EXPECT_THROW(fx.enc.backward(nn::CView<double>(g.data(), r.tokens.shape), r, scratch), Error);
  EXPECT_NO_THROW(other.enc.backward(nn::CView<double>(g.data(), r.tokens.shape), r, scratch));
}

TEST(GradText, FrozenEncoderBackwardDoesNothing) {
  Fixture fx(0.0, /*train=*/false);
  Arena arena, scratch;
  const auto e = fx.enc.encode(kPrompts, nn::RunMode{}, arena, true);
  std::vector<double> g(e.tokens.numel(), 1.0);
  fx.enc.backward(nn::CView<double>(g.data(), e.tokens.shape), e, scratch);
  for (double x : std::vector<double>(fx.grads.data(), fx.grads.data() + fx.grads.size())) ASSERT_EQ(x, 0.0);
}

}  // namespace
}  // namespace hoidini::test
