// Finite-difference gradient checks of every core/nn layer in double (engine.md 2(c)): the loss is
// L = sum(R * y) for a fixed random cotangent R, checked element by element and along random
// directions. Parameter-gradient buffers start with random values that are subtracted afterwards,
// so a backward that overwrites instead of accumulating fails; input-gradient buffers start as NaN,
// so a backward that reads them before writing fails too.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <cstring>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "nn/action_net.h"
#include "nn/activations.h"
#include "nn/attention.h"
#include "nn/batch_norm.h"
#include "nn/dropout.h"
#include "nn/embeddings.h"
#include "nn/layer_norm.h"
#include "nn/linear.h"
#include "nn/transformer.h"
#include "support/buffer.h"
#include "support/gradcheck.h"

namespace hoidini::test {
namespace {

using nn::Arena;
using nn::Binder;
using nn::CView;
using nn::Shape;
using nn::View;

bool bit_equal(const Buf& a, const Buf& b) {
  return a.data.size() == b.data.size() && std::memcmp(a.data.data(), b.data.data(), a.data.size() * 8) == 0;
}

template <class Bind>
nn::ParamLayout layout_of(Bind bind) {
  nn::ParamLayout layout;
  bind(Binder<double>(&layout));
  return layout;
}

// A module with random parameters and a gradient store pre-filled with random "prior" values.
template <class Bind>
struct Module {
  using W = decltype(std::declval<Bind>()(Binder<double>(static_cast<nn::ParamLayout*>(nullptr))));
  nn::ParamStore<double> params, grads, prior;
  W w, dw;

  Module(Bind bind, nn::Rng& rng)
      : params(layout_of(bind)),
        grads(params.layout()),
        prior(params.layout()),
        w(bind(Binder<double>(&params))),
        dw(bind(Binder<double>(&grads))) {
    const auto& entries = params.layout().entries();
    for (size_t i = 0; i < entries.size(); ++i) {
      fill_normal(params.at(i), rng, 0.3);
      // Norm scales near 1, as in a trained model.
      const std::string& n = entries[i].name;
      if (entries[i].shape.rank == 1 && n.size() >= 6 && n.compare(n.size() - 6, 6, "weight") == 0)
        for (double& x : params.at(i)) x += 1.0;
      fill_normal(prior.at(i), rng);
    }
    // Copied, not assigned: assignment would reallocate the buffer that dw points into.
    std::memcpy(grads.data(), prior.data(), sizeof(double) * static_cast<size_t>(grads.size()));
  }
  // After backward: leaves in grads what backward added.
  void remove_prior() {
    for (int64_t i = 0; i < grads.size(); ++i) grads.data()[i] -= prior.data()[i];
  }
  std::vector<GradInput> inputs() {
    std::vector<GradInput> in;
    const auto& entries = params.layout().entries();
    for (size_t i = 0; i < entries.size(); ++i)
      if (entries[i].trainable) in.push_back({entries[i].name, params.at(i), grads.at(i)});
    return in;
  }
};

// The analytic pass runs with the default thread count; the thousands of tiny forwards of the finite
// differences run on one thread, because on a busy 2-core machine every parallel region can wait
// milliseconds for the second core (minutes in all instead of a second).
void expect_gradients(const std::function<double()>& loss, const std::vector<GradInput>& inputs) {
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const std::string report = check_gradients(loss, inputs);
  omp_set_num_threads(threads);
  EXPECT_TRUE(report.empty()) << report;
}

// The checker itself must reject a slightly wrong gradient, or every test below proves nothing.
TEST(GradCheck, RejectsAWrongGradient) {
  nn::Rng rng(7);
  Buf x = randn({40}, rng), r = randn({40}, rng), y({40}), dx({40});
  auto loss = [&] {
    nn::gelu_forward<double>(y.view(), x.cview());
    return dot(r.cview(), y.cview());
  };
  nn::gelu_backward<double>(dx.view(), r.cview(), x.cview());
  EXPECT_EQ(check_gradients(loss, {{"x", x.view(), dx.cview()}}), "");
  dx.data[11] *= 1.001;
  EXPECT_NE(check_gradients(loss, {{"x", x.view(), dx.cview()}}), "");
}

TEST(GradLayers, Linear) {
  for (bool bias : {true, false}) {
    SCOPED_TRACE(bias ? "with bias" : "without bias");
    nn::Rng rng(1);
    Module m([&](auto b) { return nn::bind_linear(b, 5, 4, bias); }, rng);
    Buf x = randn({2, 3, 5}, rng), r = randn({2, 3, 4}, rng), y({2, 3, 4}), dx = nan_buf(x.shape);
    auto loss = [&] {
      nn::linear_forward<double>(y.view(), x.cview(), m.w);
      return dot(r.cview(), y.cview());
    };
    nn::linear_backward<double>(dx.view(), &m.dw, r.cview(), x.cview(), m.w);
    m.remove_prior();
    // The input-only path (null weight gradients, as in DNO) gives the same dx.
    Buf dx_only = nan_buf(x.shape);
    nn::linear_backward<double>(dx_only.view(), nullptr, r.cview(), x.cview(), m.w);
    EXPECT_TRUE(bit_equal(dx_only, dx));
    auto in = m.inputs();
    in.push_back({"x", x.view(), dx.cview()});
    expect_gradients(loss, in);
  }
}

TEST(GradLayers, LayerNorm) {
  nn::Rng rng(2);
  Module m([](auto b) { return nn::bind_layer_norm(b, 10); }, rng);
  Buf x = randn({6, 10}, rng, 2.0), r = randn({6, 10}, rng), y({6, 10}), mean({6}), rstd({6});
  for (double& v : x.data) v += 1.5;
  auto loss = [&] {
    nn::layer_norm_forward<double>(y.view(), mean.view(), rstd.view(), x.cview(), m.w);
    return dot(r.cview(), y.cview());
  };
  loss();
  Buf dx = nan_buf(x.shape);
  nn::layer_norm_backward<double>(dx.view(), &m.dw, r.cview(), x.cview(), mean.cview(), rstd.cview(), m.w);
  m.remove_prior();
  auto in = m.inputs();
  in.push_back({"x", x.view(), dx.cview()});
  expect_gradients(loss, in);
}

TEST(GradLayers, Activations) {
  struct Act {
    const char* name;
    void (*fwd)(View<double>, CView<double>);
    void (*bwd)(View<double>, CView<double>, CView<double>);
  };
  const Act acts[] = {{"gelu", nn::gelu_forward<double>, nn::gelu_backward<double>},
                      {"silu", nn::silu_forward<double>, nn::silu_backward<double>},
                      {"relu", nn::relu_forward<double>, nn::relu_backward<double>}};
  nn::Rng rng(3);
  Buf x = randn({64}, rng, 2.0), r = randn({64}, rng), y({64});
  // ReLU has a kink at 0: keep every input at least 0.05 away from it.
  for (double& v : x.data) v = v < 0 ? v - 0.05 : v + 0.05;
  for (const Act& a : acts) {
    SCOPED_TRACE(a.name);
    auto loss = [&] {
      a.fwd(y.view(), x.cview());
      return dot(r.cview(), y.cview());
    };
    Buf dx = nan_buf(x.shape);
    a.bwd(dx.view(), r.cview(), x.cview());
    expect_gradients(loss, {{"x", x.view(), dx.cview()}});
    // dx may alias dy.
    Buf inplace = r;
    a.bwd(inplace.view(), inplace.cview(), x.cview());
    EXPECT_TRUE(bit_equal(inplace, dx));
  }
}

TEST(GradLayers, BatchNorm) {
  for (bool training : {true, false}) {
    SCOPED_TRACE(training ? "train" : "eval");
    nn::Rng rng(4);
    Module m([](auto b) { return nn::bind_batch_norm(b, 5); }, rng);
    for (double& v : m.w.running_var) v = 0.5 + rng.uniform();
    Buf x = randn({12, 5}, rng, 2.0), r = randn({12, 5}, rng), y({12, 5}), mean({5}), rstd({5});
    for (double& v : x.data) v += 0.5;
    // In training the running statistics change on every call; the output does not depend on them.
    auto loss = [&] {
      nn::batch_norm_forward<double>(y.view(), mean.view(), rstd.view(), x.cview(), m.w, training);
      return dot(r.cview(), y.cview());
    };
    loss();
    Buf dx = nan_buf(x.shape);
    nn::batch_norm_backward<double>(dx.view(), &m.dw, r.cview(), x.cview(), mean.cview(), rstd.cview(), m.w,
                                    training);
    m.remove_prior();
    auto in = m.inputs();
    ASSERT_EQ(in.size(), 2u);  // weight and bias; the running statistics are buffers
    in.push_back({"x", x.view(), dx.cview()});
    expect_gradients(loss, in);
  }
}

TEST(GradLayers, Dropout) {
  nn::Rng rng(5);
  const double p = 0.3;
  const uint64_t key = 1234;
  Buf x = randn({200}, rng), r = randn({200}, rng), y({200});
  std::vector<uint8_t> keep(200), keep2(200);
  auto loss = [&] {
    nn::dropout_forward<double>(y.view(), View<uint8_t>(keep.data(), {200}), x.cview(), p, key);
    return dot(r.cview(), y.cview());
  };
  loss();
  const std::vector<uint8_t> first = keep;
  loss();
  EXPECT_EQ(keep, first) << "the same key must draw the same mask";
  nn::dropout_forward<double>(y.view(), View<uint8_t>(keep2.data(), {200}), x.cview(), p, key + 1);
  EXPECT_NE(keep2, first) << "another key must draw another mask";
  Buf dx = nan_buf(x.shape);
  nn::dropout_backward<double>(dx.view(), r.cview(), CView<uint8_t>(keep.data(), {200}), p);
  expect_gradients(loss, {{"x", x.view(), dx.cview()}});
}

TEST(GradLayers, Embedding) {
  nn::Rng rng(6);
  Module m([](auto b) { return b.param("weight", {7, 4}); }, rng);
  const std::vector<int64_t> ids = {0, 3, 3, 6, 1, 3};  // repeats must accumulate
  Buf r = randn({6, 4}, rng), y({6, 4});
  auto loss = [&] {
    nn::embedding_forward<double>(y.view(), ids.data(), m.w);
    return dot(r.cview(), y.cview());
  };
  nn::embedding_backward<double>(m.dw, r.cview(), ids.data());
  m.remove_prior();
  expect_gradients(loss, m.inputs());
}

TEST(GradLayers, Nerf) {
  nn::Rng rng(8);
  const int64_t freqs = 10;
  Buf x = randn({4, 3}, rng, 0.3), r = randn({4, nn::nerf_dim(freqs)}, rng), y({4, nn::nerf_dim(freqs)});
  auto loss = [&] {
    nn::nerf_forward<double>(y.view(), x.cview(), freqs);
    return dot(r.cview(), y.cview());
  };
  Buf dx = nan_buf(x.shape);
  nn::nerf_backward<double>(dx.view(), r.cview(), x.cview(), freqs);
  expect_gradients(loss, {{"x", x.view(), dx.cview()}});
}

TEST(GradLayers, TimestepEmbedder) {
  nn::Rng rng(9);
  const int64_t d = 8;
  Module m([&](auto b) { return nn::bind_timestep_embedder(b, d); }, rng);
  const auto pe = nn::sinusoidal_table<double>(50, d);
  const std::vector<int64_t> t = {0, 7, 19};
  Buf r = randn({3, d}, rng), y({3, d}), pe_rows({3, d}), pre({3, d}), hidden({3, d});
  nn::TimestepTape<double> tape{pe_rows.view(), pre.view(), hidden.view()};
  auto loss = [&] {
    nn::timestep_embedder_forward<double>(y.view(), t.data(), pe, m.w, tape);
    return dot(r.cview(), y.cview());
  };
  loss();
  Arena scratch(1 << 16);
  nn::timestep_embedder_backward<double>(m.dw, r.cview(), m.w, tape, scratch);
  m.remove_prior();
  expect_gradients(loss, m.inputs());
}

TEST(GradLayers, AddRowVector) {
  nn::Rng rng(10);
  Module m([](auto b) { return b.param("type_embedding", {6}); }, rng);
  const Buf x = randn({5, 6}, rng);
  Buf r = randn({5, 6}, rng), y({5, 6});
  auto loss = [&] {
    std::copy(x.data.begin(), x.data.end(), y.data.begin());
    nn::add_row_vector<double>(y.view(), m.w);
    return dot(r.cview(), y.cview());
  };
  nn::add_row_vector_backward<double>(m.dw, r.cview());
  m.remove_prior();
  expect_gradients(loss, m.inputs());
}

TEST(GradLayers, SelfAttentionWithKeyPadding) {
  const int64_t B = 2, T = 5, d = 8, H = 2;
  // Batch element 1 has its last two keys padded.
  const std::vector<uint8_t> pad = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1};
  for (bool training : {false, true}) {
    SCOPED_TRACE(training ? "train" : "eval");
    nn::Rng rng(11);
    Module m([&](auto b) { return nn::bind_mha(b, d, H); }, rng);
    const nn::AttentionDims dims{B, T, H, 0.25};
    const nn::RunMode mode{training, 99};
    Arena arena(1 << 20), scratch(1 << 20);
    auto tape = nn::AttentionTape<double>::alloc(arena, B, T, T, d, H, true, training);
    Buf x = randn({B * T, d}, rng), r = randn({B * T, d}, rng), y({B * T, d});
    auto loss = [&] {
      nn::self_attention_forward<double>(y.view(), x.cview(), pad.data(), m.w, dims, mode, tape);
      return dot(r.cview(), y.cview());
    };
    loss();
    EXPECT_EQ(tape.dropout_applied, training);
    Buf dx = nan_buf(x.shape);
    nn::self_attention_backward<double>(dx.view(), &m.dw, r.cview(), x.cview(), pad.data(), m.w, dims, tape,
                                        scratch);
    m.remove_prior();
    auto in = m.inputs();
    in.push_back({"x", x.view(), dx.cview()});
    expect_gradients(loss, in);
  }
}

// Cross-attention memory in two segments with their own buffers, as the denoiser attends to
// [time token, cached condition tokens]: A holds one token per batch element, B holds `len_b`
// tokens with padding. Tokens are projected to K/V by the attention's in_proj.
struct TwoSegmentMemory {
  int64_t batch, d, len_b;
  Buf ma, mb, kva, kvb, dkva, dkvb, dma, dmb;
  std::vector<uint8_t> pad_b;
  std::vector<nn::KVSegment<double>> segs;
  std::vector<nn::KVSegmentGrad<double>> dsegs;

  TwoSegmentMemory(int64_t batch_, int64_t d_, int64_t len_b_, std::vector<uint8_t> pad, nn::Rng& rng)
      : batch(batch_),
        d(d_),
        len_b(len_b_),
        ma(randn({batch, d}, rng)),
        mb(randn({batch * len_b, d}, rng)),
        kva({batch, 2 * d}),
        kvb({batch * len_b, 2 * d}),
        dkva(nan_buf({batch, 2 * d})),
        dkvb(nan_buf({batch * len_b, 2 * d})),
        dma(nan_buf(ma.shape)),
        dmb(nan_buf(mb.shape)),
        pad_b(std::move(pad)) {
    segs.push_back({kva.data.data(), kva.data.data() + d, 1, 2 * d, 2 * d, nullptr});
    segs.push_back({kvb.data.data(), kvb.data.data() + d, len_b, 2 * d, len_b * 2 * d, pad_b.data()});
    dsegs.push_back({dkva.data.data(), dkva.data.data() + d});
    dsegs.push_back({dkvb.data.data(), dkvb.data.data() + d});
  }
  int64_t len() const { return 1 + len_b; }
  void project(const nn::MhaW<double>& w) {
    nn::project_kv_forward<double>(kva.view(), ma.cview(), w);
    nn::project_kv_forward<double>(kvb.view(), mb.cview(), w);
  }
  // From the segment gradients (filled by the attention backward) to the memory tokens.
  void backward(const nn::MhaW<double>* dw, const nn::MhaW<double>& w) {
    nn::project_kv_backward<double>(dma.view(), dw, dkva.cview(), ma.cview(), w);
    nn::project_kv_backward<double>(dmb.view(), dw, dkvb.cview(), mb.cview(), w);
  }
  void add_inputs(std::vector<GradInput>& in) {
    in.push_back({"mem_a", ma.view(), dma.cview()});
    in.push_back({"mem_b", mb.view(), dmb.cview()});
  }
};

TEST(GradLayers, CrossAttentionOverTwoSegments) {
  const int64_t B = 2, Tq = 3, d = 8, H = 2, len_b = 4;
  for (bool training : {false, true}) {
    SCOPED_TRACE(training ? "train" : "eval");
    nn::Rng rng(12);
    Module m([&](auto b) { return nn::bind_mha(b, d, H); }, rng);
    TwoSegmentMemory mem(B, d, len_b, {0, 0, 0, 0, 0, 0, 1, 1}, rng);
    const nn::AttentionDims dims{B, Tq, H, 0.25};
    const nn::RunMode mode{training, 5};
    Arena arena(1 << 20), scratch(1 << 20);
    auto tape = nn::AttentionTape<double>::alloc(arena, B, Tq, mem.len(), d, H, false, training);
    Buf x = randn({B * Tq, d}, rng), r = randn({B * Tq, d}, rng), y({B * Tq, d});
    auto loss = [&] {
      mem.project(m.w);
      nn::cross_attention_forward<double>(y.view(), x.cview(), mem.segs, m.w, dims, mode, tape);
      return dot(r.cview(), y.cview());
    };
    loss();
    EXPECT_EQ(tape.dropout_applied, training);
    Buf dx = nan_buf(x.shape);
    nn::cross_attention_backward<double>(dx.view(), &m.dw, mem.dsegs, r.cview(), x.cview(), mem.segs, m.w,
                                         dims, tape, scratch);
    mem.backward(&m.dw, m.w);
    m.remove_prior();
    auto in = m.inputs();
    in.push_back({"x", x.view(), dx.cview()});
    mem.add_inputs(in);
    expect_gradients(loss, in);
  }
}

TEST(GradLayers, DecoderLayer) {
  const int64_t B = 2, Tq = 4, len_b = 5;
  for (bool training : {false, true}) {
    SCOPED_TRACE(training ? "train, dropout 0.2" : "eval");
    const nn::TransformerDims td{16, 2, 24, 0.2, 1e-5};
    nn::Rng rng(13);
    Module m([&](auto b) { return nn::bind_decoder_layer(b, td); }, rng);
    TwoSegmentMemory mem(B, td.dim, len_b, {0, 0, 0, 0, 0, 0, 0, 0, 1, 1}, rng);
    const nn::RunMode mode{training, 77};
    Arena arena(1 << 20), scratch(1 << 20);
    auto tape = nn::DecoderLayerTape<double>::alloc(arena, B, Tq, mem.len(), td, training);
    Buf x = randn({B * Tq, td.dim}, rng), r = randn({B * Tq, td.dim}, rng);
    auto loss = [&] {
      mem.project(m.w.multihead_attn);
      nn::decoder_layer_forward<double>(x.cview(), mem.segs, m.w, td, B, mode, tape);
      return dot(r.cview(), tape.out());
    };
    loss();
    for (bool applied :
         {tape.self_attn.dropout_applied, tape.cross_attn.dropout_applied, tape.norm1.dropout_applied,
          tape.norm2.dropout_applied, tape.norm3.dropout_applied, tape.ff.dropout_applied})
      EXPECT_EQ(applied, training);
    Buf dx = nan_buf(x.shape);
    nn::decoder_layer_backward<double>(dx.view(), &m.dw, mem.dsegs, r.cview(), x.cview(), mem.segs, m.w, td,
                                       B, tape, scratch);
    mem.backward(&m.dw.multihead_attn, m.w.multihead_attn);
    m.remove_prior();
    // DNO's backward (no weight gradients, constant memory) must give exactly the same dx.
    Buf dx_only = nan_buf(x.shape);
    nn::decoder_layer_backward<double>(dx_only.view(), nullptr, {}, r.cview(), x.cview(), mem.segs, m.w, td,
                                       B, tape, scratch);
    EXPECT_TRUE(bit_equal(dx_only, dx));
    auto in = m.inputs();
    in.push_back({"x", x.view(), dx.cview()});
    mem.add_inputs(in);
    expect_gradients(loss, in);
  }
}

TEST(GradLayers, EncoderLayerWithPadding) {
  const int64_t B = 2, T = 5;
  const std::vector<uint8_t> pad = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1};
  for (bool training : {false, true}) {
    SCOPED_TRACE(training ? "train, dropout 0.2" : "eval");
    const nn::TransformerDims td{16, 2, 24, 0.2, 1e-5};
    nn::Rng rng(14);
    Module m([&](auto b) { return nn::bind_encoder_layer(b, td); }, rng);
    const nn::RunMode mode{training, 31};
    Arena arena(1 << 20), scratch(1 << 20);
    auto tape = nn::EncoderLayerTape<double>::alloc(arena, B, T, td, training);
    Buf x = randn({B * T, td.dim}, rng), r = randn({B * T, td.dim}, rng);
    auto loss = [&] {
      nn::encoder_layer_forward<double>(x.cview(), pad.data(), m.w, td, B, mode, tape);
      return dot(r.cview(), tape.out());
    };
    loss();
    EXPECT_EQ(tape.ff.dropout_applied, training);
    Buf dx = nan_buf(x.shape);
    nn::encoder_layer_backward<double>(dx.view(), &m.dw, r.cview(), x.cview(), pad.data(), m.w, td, B, tape,
                                       scratch);
    m.remove_prior();
    Buf dx_only = nan_buf(x.shape);
    nn::encoder_layer_backward<double>(dx_only.view(), nullptr, r.cview(), x.cview(), pad.data(), m.w, td, B,
                                       tape, scratch);
    EXPECT_TRUE(bit_equal(dx_only, dx));
    auto in = m.inputs();
    in.push_back({"x", x.view(), dx.cview()});
    expect_gradients(loss, in);
  }
}

// The action classifier's network: the cross-entropy of its logits plus a random projection of its
// embedding, for two sequences whose frame counts do not divide by the segments (uneven spans).
TEST(GradLayers, ActionNet) {
  nn::Rng rng(11);
  const nn::ActionNetConfig c{7, 6, 5, 4, 3};
  Module m([&](auto b) { return nn::bind_action_net(b, c); }, rng);
  const int64_t frames[] = {8, 4}, labels[] = {2, 0};
  std::vector<Buf> xs, rs;
  for (const int64_t f : frames) xs.push_back(randn({f, 7}, rng)), rs.push_back(randn({5}, rng));
  Arena arena;
  auto loss = [&] {
    double l = 0;
    std::vector<double> probs(4);
    for (size_t i = 0; i < xs.size(); ++i) {
      const Arena::Mark mark = arena.mark();
      auto tape = nn::ActionNetTape<double>::alloc(arena, frames[i], c);
      nn::action_net_forward<double>(xs[i].cview(), m.w, c, tape);
      l += nn::softmax_cross_entropy<double>(tape.logits.data, 4, labels[i], probs.data());
      l += dot(rs[i].cview(), CView<double>(tape.embedding.data, {5}));
      arena.reset(mark);
    }
    return l;
  };
  for (size_t i = 0; i < xs.size(); ++i) {
    auto tape = nn::ActionNetTape<double>::alloc(arena, frames[i], c);
    nn::action_net_forward<double>(xs[i].cview(), m.w, c, tape);
    std::vector<double> probs(4), dlogits(4);
    nn::softmax_cross_entropy<double>(tape.logits.data, 4, labels[i], probs.data(), dlogits.data());
    nn::action_net_backward<double>(m.dw, CView<double>(dlogits.data(), {4}), rs[i].cview(), xs[i].cview(),
                                    m.w, c, tape, arena);
    arena.clear();
  }
  m.remove_prior();
  expect_gradients(loss, m.inputs());
}

}  // namespace
}  // namespace hoidini::test
