// The CPHOI network's config, parameter layout, model file, initialisation, and the guarantees of
// its forward pass (shape/timestep errors, determinism, guidance = cond/uncond combination).
#include <gtest/gtest.h>

#include "support/errors.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "nn/guided_denoiser.h"
#include "nn/init.h"
#include "nn/model_file.h"
#include "support/cphoi_fixture.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

using nn::Arena;
using nn::CView;
using nn::View;

TEST(CphoiConfig, JsonRoundTrip) {
  nn::CphoiConfig c = tiny_cphoi_config();
  c.pointnet.sa1_ratio = 0.3;
  c.cond_mask_prob = 0.25;
  const std::string j = c.to_json();
  EXPECT_EQ(nn::CphoiConfig::from_json(j).to_json(), j);
  EXPECT_EQ(j.find("[PAD]"), std::string::npos) << "the vocabulary is stored apart from the config";
}

TEST(CphoiConfig, RejectsMissingKeysWrongTypesAndBadSizes) {
  EXPECT_NE(error_of([] { nn::CphoiConfig::from_json("{\"latent_dim\": 3}"); }).find("missing 'layers'"),
            std::string::npos);
  nlohmann::json j = nlohmann::json::parse(nn::CphoiConfig::paper().to_json());
  j["heads"] = "4";
  EXPECT_NE(error_of([&] { nn::CphoiConfig::from_json(j.dump()); }).find("'heads' has the wrong type"),
            std::string::npos);
  j = nlohmann::json::parse(nn::CphoiConfig::paper().to_json());
  j["pointnet"].erase("fp_k");
  EXPECT_NE(error_of([&] { nn::CphoiConfig::from_json(j.dump()); }).find("missing 'pointnet.fp_k'"),
            std::string::npos);
  EXPECT_NE(error_of([] { nn::CphoiConfig::from_json("not json"); }).find("not valid JSON"),
            std::string::npos);
  nn::CphoiConfig c = nn::CphoiConfig::paper();
  c.heads = 3;
  EXPECT_NE(error_of([&] { c.validate(); }).find("not divisible"), std::string::npos);
  c = nn::CphoiConfig::paper();
  c.text_encoder = "bert";
  EXPECT_NE(error_of([&] { c.validate(); }).find("unknown text_encoder 'bert'"), std::string::npos);
}

TEST(CphoiLayout, PaperConfigHasTheReferenceKeysAndParameterCount) {
  const nn::ParamLayout layout = nn::cphoi_layout(nn::CphoiConfig::paper());
  for (const char* key :
       {"input_process.poseEmbedding.weight", "output_process.poseFinal.bias",
        "embed_timestep.time_embed.0.weight", "embed_timestep.time_embed.2.bias",
        "seqTransDecoder.layers.7.self_attn.in_proj_weight",
        "seqTransDecoder.layers.0.multihead_attn.out_proj.weight", "seqTransDecoder.layers.3.norm3.bias",
        "seqTransDecoder.layers.5.linear1.weight", "embed_text.weight", "embed_obj.weight",
        "init_tfm_encoder.linear.weight", "time_type_embedding", "init_tfm_type_embedding",
        "points_type_embedding", "text_type_embedding",
        "object_encoder.sa1_module.conv.local_nn.lins.0.weight",
        "object_encoder.sa2_module.conv.local_nn.norms.1.module.running_var",
        "object_encoder.sa3_module.nn.lins.2.bias", "object_encoder.fp1_module.nn.lins.2.weight"})
    EXPECT_NE(layout.find(key), nullptr) << key;
  EXPECT_EQ(layout.find("sequence_pos_encoder.pe"), nullptr)
      << "the sinusoidal table is regenerated, not stored";
  EXPECT_EQ(layout.find("seqTransDecoder.layers.8.norm1.weight"), nullptr);
  // Spec 5.10: 28,659,665 trainable parameters without DistilBERT.
  EXPECT_EQ(layout.trainable_size(), 28659665);
  EXPECT_EQ(layout.find("embed_obj.weight")->shape, (nn::Shape{512, 575}));
  EXPECT_EQ(layout.find("seqTransDecoder.layers.0.self_attn.in_proj_weight")->shape, (nn::Shape{1536, 512}));
}

TEST(DefaultInit, FollowsPyTorchRulesByName) {
  nn::ParamStore<float> p(nn::cphoi_layout(nn::CphoiConfig::paper()));
  nn::init_default(p, 3);
  auto all = [&](const std::string& name, float v) {
    for (float x : p.get(name)) ASSERT_EQ(x, v) << name;
  };
  all("seqTransDecoder.layers.0.norm1.weight", 1.f);
  all("seqTransDecoder.layers.0.norm1.bias", 0.f);
  all("seqTransDecoder.layers.0.self_attn.in_proj_bias", 0.f);
  all("seqTransDecoder.layers.0.self_attn.out_proj.bias", 0.f);
  all("object_encoder.sa1_module.conv.local_nn.norms.0.module.running_var", 1.f);
  all("object_encoder.sa1_module.conv.local_nn.norms.0.module.running_mean", 0.f);
  auto max_abs = [&](const std::string& name) {
    float m = 0;
    for (float x : p.get(name)) m = std::max(m, std::abs(x));
    return m;
  };
  const double xavier = std::sqrt(6.0 / (1536 + 512)), linear = 1.0 / std::sqrt(512.0);
  EXPECT_LE(max_abs("seqTransDecoder.layers.0.self_attn.in_proj_weight"), xavier);
  EXPECT_GT(max_abs("seqTransDecoder.layers.0.self_attn.in_proj_weight"), 0.95 * xavier);
  EXPECT_LE(max_abs("seqTransDecoder.layers.0.linear1.weight"), linear);
  EXPECT_GT(max_abs("seqTransDecoder.layers.0.linear1.bias"), 0.f);
  double ss = 0;
  for (float x : p.get("points_type_embedding")) ss += x * x;
  EXPECT_NEAR(std::sqrt(ss / 512), 0.1, 0.02);
}

TEST(ModelFile, RoundTripAndErrors) {
  CphoiFixture<float> fx(1, 2);
  const std::string dir = work_dir("model_file");
  const std::string path = dir + "/tiny.safetensors";
  nn::SafeTensorsWriter extra;
  const float mean[3] = {1, 2, 3};
  extra.add<float>("normalizer.mean", CView<float>(mean, {3}));
  nn::write_model(path, fx.cfg, fx.params, {{"trained_steps", "12"}}, std::move(extra));
  const nn::ModelFile m = nn::read_model(path);
  EXPECT_EQ(m.config.to_json(), fx.cfg.to_json());
  EXPECT_EQ(m.config.compact_text.vocab, fx.cfg.compact_text.vocab);
  EXPECT_EQ(m.metadata.at("trained_steps"), "12");
  ASSERT_TRUE(m.params.layout() == fx.params.layout());
  for (size_t i = 0; i < fx.params.layout().entries().size(); ++i)
    EXPECT_EQ(std::memcmp(m.params.at(i).data, fx.params.at(i).data, sizeof(float) * fx.params.at(i).numel()),
              0)
        << fx.params.layout().entries()[i].name;
  EXPECT_EQ(m.file.values<float>("normalizer.mean"), std::vector<float>(mean, mean + 3));

  // A safetensors file that is not a model; a model with a tensor missing; a newer format.
  nn::SafeTensorsWriter plain;
  plain.add<float>("x", CView<float>(mean, {3}));
  plain.write(dir + "/plain.safetensors");
  EXPECT_NE(
      error_of([&] { nn::read_model(dir + "/plain.safetensors"); }).find("metadata 'format' is missing"),
      std::string::npos);
  nn::SafeTensorsFile f = nn::SafeTensorsFile::read(path);
  nn::SafeTensorsWriter partial, newer;
  for (const auto& [k, v] : f.metadata()) {
    partial.set_metadata(k, v);
    newer.set_metadata(k, k == "format_version" ? "99" : v);
  }
  for (const auto& r : f.tensors()) {
    const auto vals = f.values<float>(r.name);
    const CView<float> view(vals.data(), {static_cast<int64_t>(vals.size())});
    nn::Shape s;
    for (int64_t d : r.shape) s.dims[s.rank++] = d;
    if (r.name != "embed_obj.bias") partial.add<float>(r.name, view.reshape(s));
    newer.add<float>(r.name, view.reshape(s));
  }
  partial.write(dir + "/partial.safetensors");
  newer.write(dir + "/newer.safetensors");
  EXPECT_NE(error_of([&] {
              nn::read_model(dir + "/partial.safetensors");
            }).find("missing tensors 'embed_obj.bias'"),
            std::string::npos);
  EXPECT_NE(error_of([&] { nn::read_model(dir + "/newer.safetensors"); }).find("format version 99"),
            std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(path + ".partial"));
}

TEST(Cphoi, RejectsBadShapesAndTimesteps) {
  CphoiFixture<float> fx(2, 3);
  Arena arena;
  nn::CphoiMemory<float> mem;
  fx.net->encode_condition(mem, fx.condition(arena, {}, false), nn::MemoryRows::plain(2), {}, arena, false);
  const auto& c = fx.cfg;
  std::vector<float> x0(2 * c.pred_len * c.n_feats);
  View<float> x0v(x0.data(), {2, c.pred_len, c.n_feats});
  const int64_t t_ok[2] = {0, 7}, t_bad[2] = {0, 8};
  EXPECT_NE(error_of([&] {
              fx.net->forward(x0v, fx.x_t_view(), fx.prefix_view(), t_bad, mem, {}, arena, nullptr);
            }).find("timestep 8 outside [0, 8)"),
            std::string::npos);
  EXPECT_NE(error_of([&] {
              fx.net->forward(x0v, fx.x_t_view().reshape({2, c.pred_len * c.n_feats, 1}), fx.prefix_view(),
                              t_ok, mem, {}, arena, nullptr);
            }).find("CPHOI x_t"),
            std::string::npos);
  EXPECT_NE(error_of([&] { nn::GuidedDenoiser<float>(*fx.net, mem, 3.0); }).find("not MemoryRows::guided"),
            std::string::npos);
}

TEST(Cphoi, DeterministicAndDropoutKeyed) {
  CphoiFixture<float> fx(2, 4);
  const auto& c = fx.cfg;
  Arena arena;
  nn::CphoiMemory<float> mem;
  fx.net->encode_condition(mem, fx.condition(arena, {}, false), nn::MemoryRows::plain(2), {}, arena, false);
  const int64_t n = 2 * c.pred_len * c.n_feats, t[2] = {3, 5};
  auto run = [&](const nn::RunMode& mode) {
    std::vector<float> x0(n);
    fx.net->forward(View<float>(x0.data(), {2, c.pred_len, c.n_feats}), fx.x_t_view(), fx.prefix_view(), t,
                    mem, mode, arena, nullptr);
    return x0;
  };
  EXPECT_EQ(run({}), run({}));
  EXPECT_EQ(run({true, 1}), run({true, 1}));
  EXPECT_NE(run({true, 1}), run({true, 2}));
  EXPECT_NE(run({true, 1}), run({}));
}

// Guidance batches cond and uncond rows; it must equal combining two separate plain calls.
TEST(Cphoi, GuidanceEqualsCombinationOfSeparateCalls) {
  CphoiFixture<float> fx(2, 5);
  const auto& c = fx.cfg;
  Arena arena;
  const auto cond = fx.condition(arena, {}, false);
  nn::CphoiMemory<float> guided_mem, cond_mem, uncond_mem;
  fx.net->encode_condition(guided_mem, cond, nn::MemoryRows::guided(2), {}, arena, false);
  fx.net->encode_condition(cond_mem, cond, nn::MemoryRows::plain(2), {}, arena, false);
  fx.net->encode_condition(uncond_mem, cond, nn::MemoryRows::text_dropout({1, 1}), {}, arena, false);
  const int64_t n = 2 * c.pred_len * c.n_feats, t[2] = {6, 6};
  const nn::Shape s{2, c.pred_len, c.n_feats};
  std::vector<float> guided(n), xc(n), xu(n), plain(n);
  const double scale = 2.5;
  nn::GuidedDenoiser<float>(*fx.net, guided_mem, scale)
      .forward(View<float>(guided.data(), s), fx.x_t_view(), fx.prefix_view(), 6, arena, nullptr);
  fx.net->forward(View<float>(xc.data(), s), fx.x_t_view(), fx.prefix_view(), t, cond_mem, {}, arena,
                  nullptr);
  fx.net->forward(View<float>(xu.data(), s), fx.x_t_view(), fx.prefix_view(), t, uncond_mem, {}, arena,
                  nullptr);
  double worst = 0, scale_ref = 0;
  for (int64_t i = 0; i < n; ++i) {
    const double ref = xu[i] + scale * (xc[i] - xu[i]);
    worst = std::max(worst, std::abs(guided[i] - ref));
    scale_ref = std::max(scale_ref, std::abs(ref));
  }
  EXPECT_LE(worst, 1e-5 * scale_ref);
  EXPECT_GT(std::abs(xc[0] - xu[0]), 1e-4) << "the text must matter, or this test proves nothing";
  // Scale 1 is the plain conditional call itself.
  nn::GuidedDenoiser<float>(*fx.net, cond_mem, 1.0)
      .forward(View<float>(plain.data(), s), fx.x_t_view(), fx.prefix_view(), 6, arena, nullptr);
  EXPECT_EQ(plain, xc);
}

}  // namespace
}  // namespace hoidini::test

namespace hoidini::test {
namespace {

TEST(CphoiConfig, ValidateRejectsFieldsThatWouldNotBuildANetwork) {
  auto rejects = [](auto mutate, const std::string& part) {
    nn::CphoiConfig c = tiny_cphoi_config();
    mutate(c);
    EXPECT_TRUE(contains(error_of([&] { c.validate(); }), part)) << part;
  };
  rejects([](auto& c) { c.compact_text.heads = 0; }, "text encoder sizes must be positive");
  rejects([](auto& c) { c.pointnet.fp_k = 0; }, "fp_k must be at least 1");
  rejects([](auto& c) { c.pointnet.max_neighbors = 0; }, "max_neighbors");
  rejects([](auto& c) { c.pointnet.sa1_radius = 0; }, "radii must be positive");
  rejects([](auto& c) { c.pointnet.sa2_ratio = 1.5; }, "ratios must be in (0, 1]");
  rejects([](auto& c) { c.pointnet.sa3 = {}; }, "pointnet widths");
  rejects([](auto& c) { c.nerf_freqs = -1; }, "nerf_freqs");
  rejects([](auto& c) { c.diffusion_steps = 0; }, "diffusion_steps");
}

TEST(Cphoi, RejectsAMemoryOrTapeOfAnotherModelAndAMissingTextMask) {
  CphoiFixture<float> a(1, 3);
  nn::CphoiConfig deeper = tiny_cphoi_config();
  deeper.layers = 3;
  CphoiFixture<float> b(1, 3, deeper);
  Arena arena;
  nn::CphoiMemory<float> mem_a;
  a.net->encode_condition(mem_a, a.condition(arena, {}, false), nn::MemoryRows::plain(1), {}, arena, false);
  const auto& c = a.cfg;
  std::vector<float> x0(c.pred_len * c.n_feats);
  const int64_t t[1] = {2};
  View<float> x0v(x0.data(), {1, c.pred_len, c.n_feats});
  EXPECT_TRUE(contains(
      error_of([&] { b.net->forward(x0v, b.x_t_view(), b.prefix_view(), t, mem_a, {}, arena, nullptr); }),
      "memory was not built by a model of this config"));
  // A guided denoiser's gradient views must match its batch.
  nn::CphoiMemory<float> guided;
  a.net->encode_condition(guided, a.condition(arena, {}, false), nn::MemoryRows::guided(1), {}, arena, false);
  const nn::GuidedDenoiser<float> den(*a.net, guided, 2.0);
  nn::CphoiTape<float> tape;
  den.forward(x0v, a.x_t_view(), a.prefix_view(), 1, arena, &tape);
  EXPECT_TRUE(contains(error_of([&] { den.backward(View<float>{}, x0v, tape, arena); }), "d_xt is required"));
  // External text features without their padding mask.
  auto cond = a.condition(arena, {}, false);
  cond.text.pad.pop_back();
  nn::CphoiMemory<float> m;
  EXPECT_TRUE(contains(
      error_of([&] { a.net->encode_condition(m, cond, nn::MemoryRows::plain(1), {}, arena, false); }),
      "text padding mask"));
}

// Same threads, same inputs -> the same bits, at sizes where OpenMP and Eigen's threading engage
// (230 rows of 128 channels: row-parallel LayerNorm, threaded GEMMs, per-thread partial sums).
TEST(Cphoi, BitIdenticalRepeatsAtThreadedSizes) {
  nn::CphoiConfig cfg = tiny_cphoi_config();
  cfg.latent_dim = 128;
  cfg.heads = 4;
  cfg.ff = 256;
  cfg.n_feats = 64;
  cfg.context_len = 15;
  cfg.pred_len = 100;
  cfg.n_points = 64;
  CphoiFixture<float> fx(2, 9, cfg);
  const int64_t n = 2 * cfg.pred_len * cfg.n_feats;
  nn::Rng rng(10);
  std::vector<float> cot(n);
  for (auto& v : cot) v = static_cast<float>(rng.normal());
  auto run = [&] {
    Arena arena;
    fx.grads.zero();
    nn::CphoiMemory<float> mem;
    const nn::RunMode mode{true, 77};
    fx.net->encode_condition(mem, fx.condition(arena, mode.sub(1), true),
                             nn::MemoryRows::text_dropout({0, 1}), mode.sub(2), arena, true);
    std::vector<float> x0(n), dx(n);
    const int64_t t[2] = {1, 6};
    nn::CphoiTape<float> tape;
    const nn::Shape s{2, cfg.pred_len, cfg.n_feats};
    fx.net->forward(View<float>(x0.data(), s), fx.x_t_view(), fx.prefix_view(), t, mem, mode.sub(3), arena,
                    &tape);
    fx.net->backward(View<float>(dx.data(), s), CView<float>(cot.data(), s), mem, tape, true, arena);
    fx.net->backward_condition(mem, arena);
    std::vector<float> all(x0);
    all.insert(all.end(), dx.begin(), dx.end());
    all.insert(all.end(), fx.grads.data(), fx.grads.data() + fx.grads.size());
    return all;
  };
  const auto first = run();
  EXPECT_TRUE(first == run());
}

}  // namespace
}  // namespace hoidini::test
