// Parity of the action classifier's network (nn/action_net.h) with its PyTorch twin
// (tests/reference/twin_action_net.py), live: logits, embeddings and the parameter gradients of the
// mean cross-entropy over two sequences of uneven segment spans, in float32.
#include <gtest/gtest.h>

#include "nn/action_net.h"
#include "support/parity.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

constexpr double kTol = 1e-4;

TEST(ParityActionNet, LogitsEmbeddingsAndGradients) {
  const auto f = run_twin("twin_action_net.py", {}, "action_net");
  const nn::ActionNetConfig c{19, 16, 12, 5, 4};
  TwinModule m(f, [&](auto b) { return nn::bind_action_net(b, c); });
  const std::vector<int64_t> labels = read_ints(f, "input.labels");
  std::vector<float> logits, embedding;
  nn::Arena arena;
  for (int i = 0; i < 2; ++i) {
    const Tensor x = read_tensor(f, "input.x" + std::to_string(i));
    auto tape = nn::ActionNetTape<float>::alloc(arena, x.shape[0], c);
    nn::action_net_forward<float>(x.cview(), m.w, c, tape);
    logits.insert(logits.end(), tape.logits.data, tape.logits.data + c.classes);
    embedding.insert(embedding.end(), tape.embedding.data, tape.embedding.data + c.embed);
    std::vector<float> probs(c.classes), dlogits(c.classes);
    nn::softmax_cross_entropy<float>(tape.logits.data, c.classes, labels[i], probs.data(), dlogits.data(),
                                     0.5f);
    nn::action_net_backward<float>(m.dw, nn::CView<float>(dlogits.data(), {c.classes}), {}, x.cview(), m.w, c,
                                   tape, arena);
    arena.clear();
  }
  expect_match(f, "output.logits", logits.data(), int64_t(logits.size()), kTol);
  expect_match(f, "output.embedding", embedding.data(), int64_t(embedding.size()), kTol);
  expect_param_grads_match(f, m.grads, kTol);
}

}  // namespace
}  // namespace hoidini::test
