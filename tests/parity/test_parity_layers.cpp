// Parity of every core/nn layer with its PyTorch twin (tests/reference/twin_layers.py), live:
// forward outputs, input gradients and parameter gradients, in float32.
#include <gtest/gtest.h>

#include "nn/activations.h"
#include "nn/attention.h"
#include "nn/batch_norm.h"
#include "nn/embeddings.h"
#include "nn/layer_norm.h"
#include "nn/linear.h"
#include "nn/transformer.h"
#include "support/parity.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

using nn::Arena;
using nn::Binder;
using nn::CView;
using nn::View;

constexpr double kTol = 1e-4;

nn::SafeTensorsFile twin(const std::string& c) {
  return run_twin("twin_layers.py", {"--case", c}, "layer_" + c);
}

TEST(ParityLayers, Linear) {
  auto f = twin("linear");
  TwinModule m(f, [](auto b) { return nn::bind_linear(b, 37, 23); });
  Tensor x = read_tensor(f, "input.x");
  Tensor y{std::vector<float>(2 * 5 * 23), {2, 5, 23}};
  nn::linear_forward<float>(y.view(), x.cview(), m.w);
  expect_match(f, "output.y", y.cview(), kTol);
  Tensor dy = read_tensor(f, "cotangent.y"), dx = zeros_like(x);
  nn::linear_backward<float>(dx.view(), &m.dw, dy.cview(), x.cview(), m.w);
  expect_match(f, "grad.input.x", dx.cview(), kTol);
  expect_param_grads_match(f, m.grads, kTol);
}

TEST(ParityLayers, LayerNorm) {
  auto f = twin("layer_norm");
  TwinModule m(f, [](auto b) { return nn::bind_layer_norm(b, 48); });
  Tensor x = read_tensor(f, "input.x"), y = zeros_like(x);
  std::vector<float> mean(10), rstd(10);
  View<float> mv(mean.data(), {10}), rv(rstd.data(), {10});
  nn::layer_norm_forward<float>(y.view(), mv, rv, x.cview(), m.w);
  expect_match(f, "output.y", y.cview(), kTol);
  Tensor dy = read_tensor(f, "cotangent.y"), dx = zeros_like(x);
  nn::layer_norm_backward<float>(dx.view(), &m.dw, dy.cview(), x.cview(), mv, rv, m.w);
  expect_match(f, "grad.input.x", dx.cview(), kTol);
  expect_param_grads_match(f, m.grads, kTol);
}

TEST(ParityLayers, Activations) {
  auto f = twin("activations");
  Tensor x = read_tensor(f, "input.x"), y = zeros_like(x), dx = zeros_like(x), part = zeros_like(x);
  struct Act {
    const char* name;
    void (*fwd)(View<float>, CView<float>);
    void (*bwd)(View<float>, CView<float>, CView<float>);
  };
  const Act acts[] = {{"gelu", nn::gelu_forward<float>, nn::gelu_backward<float>},
                      {"silu", nn::silu_forward<float>, nn::silu_backward<float>},
                      {"relu", nn::relu_forward<float>, nn::relu_backward<float>}};
  for (const auto& a : acts) {
    a.fwd(y.view(), x.cview());
    expect_match(f, std::string("output.") + a.name, y.cview(), kTol);
    Tensor dy = read_tensor(f, std::string("cotangent.") + a.name);
    a.bwd(part.view(), dy.cview(), x.cview());
    for (size_t i = 0; i < dx.data.size(); ++i) dx.data[i] += part.data[i];
  }
  expect_match(f, "grad.input.x", dx.cview(), kTol);
}

void batch_norm_case(const std::string& c, bool training) {
  auto f = twin(c);
  TwinModule m(f, [](auto b) { return nn::bind_batch_norm(b, 16); });
  Tensor x = read_tensor(f, "input.x"), y = zeros_like(x);
  std::vector<float> mean(16), rstd(16);
  View<float> mv(mean.data(), {16}), rv(rstd.data(), {16});
  nn::batch_norm_forward<float>(y.view(), mv, rv, x.cview(), m.w, training);
  expect_match(f, "output.y", y.cview(), kTol);
  if (training) {
    expect_match(f, "after.running_mean", m.w.running_mean, kTol);
    expect_match(f, "after.running_var", m.w.running_var, kTol);
  }
  Tensor dy = read_tensor(f, "cotangent.y"), dx = zeros_like(x);
  nn::batch_norm_backward<float>(dx.view(), &m.dw, dy.cview(), x.cview(), mv, rv, m.w, training);
  expect_match(f, "grad.input.x", dx.cview(), kTol);
  expect_param_grads_match(f, m.grads, kTol);
}
TEST(ParityLayers, BatchNormTrain) {
  batch_norm_case("batch_norm_train", true);
}
TEST(ParityLayers, BatchNormEval) {
  batch_norm_case("batch_norm_eval", false);
}

TEST(ParityLayers, Embedding) {
  auto f = twin("embedding");
  TwinModule m(f, [](auto b) { return b.param("weight", {50, 16}); });
  const auto ids = read_ints(f, "input.ids");
  Tensor y{std::vector<float>(ids.size() * 16), {static_cast<int64_t>(ids.size()), 16}};
  nn::embedding_forward<float>(y.view(), ids.data(), m.w);
  expect_match(f, "output.y", y.cview(), kTol);
  Tensor dy = read_tensor(f, "cotangent.y");
  nn::embedding_backward<float>(m.dw, dy.cview().reshape(y.shape), ids.data());
  expect_param_grads_match(f, m.grads, kTol);
}

TEST(ParityLayers, SelfAttention) {
  auto f = twin("self_attention");
  TwinModule m(f, [](auto b) { return nn::bind_mha(b, 32, 4); });
  Tensor x = read_tensor(f, "input.x"), y = zeros_like(x);
  const auto pad = read_mask(f, "input.key_pad");
  const nn::AttentionDims dims{3, 7, 4, 0.0};
  Arena arena;
  auto tape = nn::AttentionTape<float>::alloc(arena, 3, 7, 7, 32, 4, true, false);
  nn::self_attention_forward<float>(y.view(), x.cview(), pad.data(), m.w, dims, {}, tape);
  expect_match(f, "output.y", y.cview(), kTol);
  Tensor dy = read_tensor(f, "cotangent.y"), dx = zeros_like(x);
  nn::self_attention_backward<float>(dx.view(), &m.dw, dy.cview(), x.cview(), pad.data(), m.w, dims, tape,
                                     arena);
  expect_match(f, "grad.input.x", dx.cview(), kTol);
  expect_param_grads_match(f, m.grads, kTol);
}

// Projects memory to K/V and splits it into two segments (the first `split` keys, then the rest),
// as the denoiser does with [time token, cached memory].
struct SplitMemory {
  std::vector<float> kv, dkv;
  std::vector<uint8_t> pad_a, pad_b;
  std::vector<nn::KVSegment<float>> segs;
  std::vector<nn::KVSegmentGrad<float>> dsegs;
  SplitMemory(const nn::MhaW<float>& w, CView<float> mem, const std::vector<uint8_t>& pad, int64_t batch,
              int64_t n, int64_t split) {
    const int64_t d = w.dim();
    kv.assign(batch * n * 2 * d, 0.f);
    dkv.assign(kv.size(), 0.f);
    nn::project_kv_forward<float>(View<float>(kv.data(), {batch * n, 2 * d}), mem, w);
    for (int64_t b = 0; b < batch; ++b)
      for (int64_t j = 0; j < n; ++j) (j < split ? pad_a : pad_b).push_back(pad[b * n + j]);
    const int64_t stride = n * 2 * d;
    segs.push_back({kv.data(), kv.data() + d, split, 2 * d, stride, pad_a.data()});
    segs.push_back(
        {kv.data() + split * 2 * d, kv.data() + split * 2 * d + d, n - split, 2 * d, stride, pad_b.data()});
    dsegs.push_back({dkv.data(), dkv.data() + d});
    dsegs.push_back({dkv.data() + split * 2 * d, dkv.data() + split * 2 * d + d});
  }
};

TEST(ParityLayers, CrossAttentionOverSegments) {
  auto f = twin("cross_attention");
  TwinModule m(f, [](auto b) { return nn::bind_mha(b, 32, 4); });
  Tensor x = read_tensor(f, "input.x"), mem = read_tensor(f, "input.mem"), y = zeros_like(x);
  const auto pad = read_mask(f, "input.key_pad");
  SplitMemory sm(m.w, mem.cview(), pad, 3, 9, 1);
  const nn::AttentionDims dims{3, 6, 4, 0.0};
  Arena arena;
  auto tape = nn::AttentionTape<float>::alloc(arena, 3, 6, 9, 32, 4, false, false);
  nn::cross_attention_forward<float>(y.view(), x.cview(), sm.segs, m.w, dims, {}, tape);
  expect_match(f, "output.y", y.cview(), kTol);
  Tensor dy = read_tensor(f, "cotangent.y"), dx = zeros_like(x), dmem = zeros_like(mem);
  nn::cross_attention_backward<float>(dx.view(), &m.dw, sm.dsegs, dy.cview(), x.cview(), sm.segs, m.w, dims,
                                      tape, arena);
  nn::project_kv_backward<float>(dmem.view(), &m.dw, CView<float>(sm.dkv.data(), {27, 64}), mem.cview(), m.w);
  expect_match(f, "grad.input.x", dx.cview(), kTol);
  expect_match(f, "grad.input.mem", dmem.cview(), kTol);
  expect_param_grads_match(f, m.grads, kTol);
}

TEST(ParityLayers, DecoderLayer) {
  auto f = twin("decoder_layer");
  const nn::TransformerDims td{32, 4, 48, 0.0, 1e-5};
  TwinModule m(f, [&](auto b) { return nn::bind_decoder_layer(b, td); });
  Tensor x = read_tensor(f, "input.x"), mem = read_tensor(f, "input.mem");
  const auto pad = read_mask(f, "input.key_pad");
  SplitMemory sm(m.w.multihead_attn, mem.cview(), pad, 2, 10, 1);
  Arena arena;
  auto tape = nn::DecoderLayerTape<float>::alloc(arena, 2, 7, 10, td, false);
  nn::decoder_layer_forward<float>(x.cview(), sm.segs, m.w, td, 2, {}, tape);
  expect_match(f, "output.y", tape.out(), kTol);
  Tensor dy = read_tensor(f, "cotangent.y"), dx = zeros_like(x), dmem = zeros_like(mem);
  nn::decoder_layer_backward<float>(dx.view(), &m.dw, sm.dsegs, dy.cview(), x.cview(), sm.segs, m.w, td, 2,
                                    tape, arena);
  nn::project_kv_backward<float>(dmem.view(), &m.dw.multihead_attn, CView<float>(sm.dkv.data(), {20, 64}),
                                 mem.cview(), m.w.multihead_attn);
  expect_match(f, "grad.input.x", dx.cview(), kTol);
  expect_match(f, "grad.input.mem", dmem.cview(), kTol);
  expect_param_grads_match(f, m.grads, kTol);
}

TEST(ParityLayers, EncoderLayer) {
  auto f = twin("encoder_layer");
  const nn::TransformerDims td{32, 4, 48, 0.0, 1e-5};
  TwinModule m(f, [&](auto b) { return nn::bind_encoder_layer(b, td); });
  Tensor x = read_tensor(f, "input.x");
  const auto pad = read_mask(f, "input.key_pad");
  Arena arena;
  auto tape = nn::EncoderLayerTape<float>::alloc(arena, 3, 8, td, false);
  nn::encoder_layer_forward<float>(x.cview(), pad.data(), m.w, td, 3, {}, tape);
  // Outputs at padded query positions are not used downstream (they are masked as keys), but
  // PyTorch's autograd path computes them the same way, so all positions are compared.
  expect_match(f, "output.y", tape.out(), kTol);
  Tensor dy = read_tensor(f, "cotangent.y"), dx = zeros_like(x);
  nn::encoder_layer_backward<float>(dx.view(), &m.dw, dy.cview(), x.cview(), pad.data(), m.w, td, 3, tape,
                                    arena);
  expect_match(f, "grad.input.x", dx.cview(), kTol);
  expect_param_grads_match(f, m.grads, kTol);
}

TEST(ParityLayers, TimestepEmbedder) {
  auto f = twin("timestep_embedder");
  TwinModule m(f, [](auto b) { return nn::bind_timestep_embedder(b, 32); });
  const auto pe = nn::sinusoidal_table<float>(5000, 32);
  expect_match(f, "pe_table", pe.data(), 200 * 32, kTol);
  const auto t = read_ints(f, "input.t");
  Arena arena;
  nn::TimestepTape<float> tape{arena.alloc<float>({4, 32}), arena.alloc<float>({4, 32}),
                               arena.alloc<float>({4, 32})};
  View<float> y = arena.alloc<float>({4, 32});
  nn::timestep_embedder_forward<float>(y, t.data(), pe, m.w, tape);
  expect_match(f, "output.y", y, kTol);
  Tensor dy = read_tensor(f, "cotangent.y");
  nn::timestep_embedder_backward<float>(m.dw, dy.cview(), m.w, tape, arena);
  expect_param_grads_match(f, m.grads, kTol);
}

TEST(ParityLayers, NerfEncoding) {
  auto f = twin("nerf");
  Tensor x = read_tensor(f, "input.x");
  Tensor y{std::vector<float>(20 * 63), {20, 63}};
  nn::nerf_forward<float>(y.view(), x.cview(), 10);
  expect_match(f, "output.y", y.cview(), kTol);
  Tensor dy = read_tensor(f, "cotangent.y"), dx = zeros_like(x);
  nn::nerf_backward<float>(dx.view(), dy.cview(), x.cview(), 10);
  expect_match(f, "grad.input.x", dx.cview(), kTol);
}

TEST(ParityLayers, RootTransformFeatures) {
  auto f = twin("root_transform");
  Tensor tfm = read_tensor(f, "input.tfm");
  Tensor y{std::vector<float>(5 * 72), {5, 72}};
  nn::root_transform_features<float>(y.view(), tfm.cview());
  expect_match(f, "output.y", y.cview(), kTol);
}

}  // namespace
}  // namespace hoidini::test
