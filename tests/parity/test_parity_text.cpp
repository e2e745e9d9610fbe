// Parity of the word tokenizer and the compact text encoder with their PyTorch twin
// (tests/reference/twin_text.py): vocabulary, token ids and masks exactly; outputs and all
// parameter gradients in float32.
#include <gtest/gtest.h>

#include <sstream>

#include "nn/text_encoder.h"
#include "support/parity.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

constexpr double kTol = 1e-4;

std::vector<std::string> lines(const std::string& s) {
  std::vector<std::string> out;
  std::istringstream in(s);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

TEST(ParityText, CompactTextEncoder) {
  auto f = run_twin("twin_text.py", {}, "text");
  const auto& meta = f.metadata();
  const auto corpus = lines(meta.at("corpus")), prompts = lines(meta.at("prompts"));
  const nn::CompactTextConfig cfg{.vocab = lines(meta.at("vocab")),
                                  .dim = 32,
                                  .layers = 2,
                                  .heads = 4,
                                  .ff = 48,
                                  .max_len = 12,
                                  .dropout = 0.0};

  EXPECT_EQ(nn::WordTokenizer::build_vocab(corpus, std::stoul(meta.at("max_size"))), cfg.vocab);
  const nn::TokenBatch tb = nn::tokenize(nn::WordTokenizer(cfg.vocab), prompts, cfg.max_len);
  EXPECT_EQ(tb.ids, read_ints(f, "input.ids"));
  EXPECT_EQ(tb.pad, read_mask(f, "input.pad"));

  TwinModule m(f, [&](auto b) { return nn::bind_compact_text(b, cfg); });
  nn::CompactTextEncoder<float> enc(cfg, m.w, &m.dw);
  nn::Arena arena, scratch;
  // Training mode with dropout 0, as the twin runs.
  const auto e = enc.encode(prompts, nn::RunMode{true, 7}, arena, /*record=*/true);
  ASSERT_EQ(e.batch, tb.batch);
  ASSERT_EQ(e.len, tb.len);
  EXPECT_EQ(e.pad, tb.pad);
  // All positions are compared, padded ones included: PyTorch's autograd path computes padded
  // queries as ours does (attending to the valid keys), and the twin's cotangent is non-zero there
  // too, so the gradients also cover the paths through padded positions.
  expect_match(f, "output.tokens", e.tokens, kTol);
  Tensor dy = read_tensor(f, "cotangent.tokens");
  enc.backward(dy.cview(), e, scratch);
  expect_param_grads_match(f, m.grads, kTol);
}

}  // namespace
}  // namespace hoidini::test
