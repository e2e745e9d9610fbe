// hoidini-bench: the C++ half of scripts/bench-denoiser.
//
//   hoidini-bench denoiser --config paper|small|MODEL_FILE --out FILE [--reps N] [--threads N] [--text-len L]
//
// Builds a CPHOI network with default-initialised weights (or a model file's config and trained
// weights, e.g. models/embedded.safetensors, to budget its DDIM and DNO) and a random condition, times one
// classifier-free-guided denoiser call (cond + uncond batched) forward, and forward plus backward
// to x_t, and writes weights, inputs and our results to FILE so that the PyTorch side can time the
// same work and check that it computes the same numbers. Also times one DNO step's network work:
// the whole DDIM chain forward and backward to z, with stored or recomputed activations. Prints one
// JSON object on stdout.
#include <omp.h>
#include <sys/resource.h>

#include <Eigen/Core>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "diffusion/chain_grad.h"
#include "geometry/mesh_io.h"
#include "geometry/sampling.h"
#include "nn/cphoi.h"
#include "nn/gemm.h"
#include "nn/guided_denoiser.h"
#include "nn/init.h"
#include "nn/model_file.h"
#include "nn/safetensors.h"
#include "data_paths.h"
#include "object_library.h"
#include "peak_flops.h"

namespace hoidini::tools {
namespace {

using nn::Arena;
using nn::CView;
using nn::Shape;
using nn::View;
using Clock = std::chrono::steady_clock;

struct Args {
  std::string config = "paper", out;
  int reps = 10, threads = 2;
  int64_t text_len = 16;
  double guidance = 3.0;
};

[[noreturn]] void usage(const std::string& why) {
  std::fprintf(stderr,
               "hoidini-bench: %s\nusage: hoidini-bench denoiser --config paper|small|MODEL_FILE --out FILE [--reps N] "
               "[--threads N] [--text-len L]\n",
               why.c_str());
  std::exit(2);
}

Args parse(int argc, char** argv) {
  if (argc < 2 || std::string(argv[1]) != "denoiser") usage("the only benchmark is 'denoiser'");
  Args a;
  for (int i = 2; i < argc; ++i) {
    const std::string k = argv[i];
    if (i + 1 >= argc) usage("missing value for " + k);
    const std::string v = argv[++i];
    try {
      if (k == "--config")
        a.config = v;
      else if (k == "--out")
        a.out = v;
      else if (k == "--reps")
        a.reps = std::stoi(v);
      else if (k == "--threads")
        a.threads = std::stoi(v);
      else if (k == "--text-len")
        a.text_len = std::stoll(v);
      else
        usage("unknown option " + k);
    } catch (const std::logic_error&) {
      usage("bad value '" + v + "' for " + k);
    }
  }
  if (a.out.empty()) usage("--out is required");
  if (a.config != "paper" && a.config != "small" && !std::filesystem::is_regular_file(a.config))
    usage("--config must be paper, small or a model file");
  if (a.reps < 1 || a.threads < 1 || a.text_len < 1)
    usage("--reps, --threads and --text-len must be positive");
  return a;
}

// The network under test: a named config with default-initialised weights, or a model file's
// config and trained weights (read once).
struct Network {
  nn::CphoiConfig cfg;
  nn::ParamStore<float> params;
};
Network make_network(const std::string& name) {
  if (name != "paper" && name != "small") {
    nn::ModelFile m = nn::read_model(name);
    m.config.dropout = 0.0;
    return {std::move(m.config), std::move(m.params)};
  }
  nn::CphoiConfig c = nn::CphoiConfig::paper();
  c.dropout = 0.0;
  if (name == "small") {
    c.latent_dim = 128;
    c.layers = 4;
    c.heads = 4;
    c.ff = 256;
    c.n_points = 128;
    c.pointnet.out_dim = 128;
  }
  nn::ParamStore<float> params(nn::cphoi_layout(c));
  nn::init_default(params, 1);
  return {std::move(c), std::move(params)};
}

// GEMM FLOPs of one call over R rows (forward) and of its backward to x_t.
struct Flops {
  double fwd = 0, bwd = 0;
};
Flops count_flops(const nn::CphoiConfig& c, double R, double L) {
  const double T = static_cast<double>(c.frames()), P = static_cast<double>(c.pred_len),
               d = static_cast<double>(c.latent_dim);
  const double ff = static_cast<double>(c.ff), F = static_cast<double>(c.n_feats);
  const double nm = 2 + static_cast<double>(c.n_points) + L, M = R * T;
  const double attn_self = 2 * R * T * T * d, attn_cross = 2 * R * T * nm * d;
  Flops f;
  const double layer_fwd = 2 * M * d * 3 * d + 2 * attn_self + 3 * 2 * M * d * d + 2 * attn_cross +
                           2 * R * d * 2 * d + 2 * 2 * M * d * ff;
  const double layer_bwd =
      2 * M * d * 3 * d + 4 * attn_self + 3 * 2 * M * d * d + 2 * attn_cross + 2 * 2 * M * d * ff;
  f.fwd = c.layers * layer_fwd + 2 * M * F * d + 2 * R * P * d * F;
  f.bwd = c.layers * layer_bwd + 2 * R * P * F * d + 2 * R * P * d * F;
  return f;
}

struct Stats {
  double median = 0, min = 0;
};
template <class F>
Stats time_ms(int reps, F&& f) {
  f();  // warm-up (allocations, caches)
  std::vector<double> ms;
  for (int i = 0; i < reps; ++i) {
    const auto t0 = Clock::now();
    f();
    ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  return {ms[ms.size() / 2], ms.front()};
}

nlohmann::json gemm_rates(const nn::CphoiConfig& c, int reps) {
  const int64_t M = 2 * c.frames(), d = c.latent_dim;
  struct Case {
    const char* what;
    int64_t m, k, n;
    nn::Op opb;
  };
  const Case cases[] = {{"self-attn qkv x W^T", M, d, 3 * d, nn::Op::T},
                        {"out/q proj x W^T", M, d, d, nn::Op::T},
                        {"ff1 x W^T", M, d, c.ff, nn::Op::T},
                        {"ff2 x W^T", M, c.ff, d, nn::Op::T},
                        {"input x W^T", M, c.n_feats, d, nn::Op::T},
                        {"dX qkv dY W", M, 3 * d, d, nn::Op::N},
                        {"dX ff1 dY W", M, c.ff, d, nn::Op::N}};
  nlohmann::json out = nlohmann::json::array();
  for (const auto& cs : cases) {
    std::vector<float> a(cs.m * cs.k, 0.5f), b(cs.k * cs.n, 0.25f), y(cs.m * cs.n);
    const nn::MatRef<const float> am{a.data(), cs.m, cs.k, cs.k};
    const nn::MatRef<const float> bm = cs.opb == nn::Op::T
                                           ? nn::MatRef<const float>{b.data(), cs.n, cs.k, cs.k}
                                           : nn::MatRef<const float>{b.data(), cs.k, cs.n, cs.n};
    const Stats s = time_ms(reps * 10, [&] {
      nn::gemm<float>(nn::Op::N, cs.opb, 1.f, am, bm, 0.f, {y.data(), cs.m, cs.n, cs.n});
    });
    out.push_back({{"gemm", cs.what},
                   {"shape", std::to_string(cs.m) + "x" + std::to_string(cs.k) + "x" + std::to_string(cs.n)},
                   {"gflops", 2.0 * cs.m * cs.k * cs.n / (s.median * 1e6)}});
  }
  return out;
}

int run(const Args& a) {
  omp_set_num_threads(a.threads);
  Eigen::setNbThreads(a.threads);
  Network network = make_network(a.config);
  const nn::CphoiConfig& cfg = network.cfg;
  nn::ParamStore<float>& params = network.params;
  const int64_t B = 1, N = cfg.n_points, L = a.text_len, P = cfg.pred_len, C = cfg.context_len,
                F = cfg.n_feats;
  nn::Cphoi<float> net(cfg, params);

  // The condition: 512 surface samples of the library mug (centred, as the encoder sees it), a
  // yawed root transform, random text features.
  nn::Rng rng(7);
  geometry::Mesh mug = api::ObjectLibrary::open(api::resolve_data_paths().objects).mesh("mug");
  geometry::centre_at_vertex_mean(mug);
  const geometry::SurfaceSamples cloud = geometry::sample_surface(mug, B * N, rng);
  const std::vector<float>& pts = cloud.points;
  const std::vector<float>& nrm = cloud.normals;
  std::vector<float> tfm(16 * B, 0.f), text(B * L * cfg.text_feature_dim());
  const double yaw = 0.7;
  const float R[16] = {float(std::cos(yaw)),
                       float(-std::sin(yaw)),
                       0,
                       0.1f,
                       float(std::sin(yaw)),
                       float(std::cos(yaw)),
                       0,
                       -0.2f,
                       0,
                       0,
                       1,
                       0.9f,
                       0,
                       0,
                       0,
                       1};
  std::memcpy(tfm.data(), R, sizeof R);
  for (auto& v : text) v = static_cast<float>(rng.normal());
  std::vector<float> x_t(B * P * F), prefix(B * C * F), cot(B * P * F);
  for (auto& v : x_t) v = static_cast<float>(rng.normal());
  for (auto& v : prefix) v = static_cast<float>(rng.normal());
  for (auto& v : cot) v = static_cast<float>(rng.normal());
  const int64_t t = 5;

  CView<float> pos(pts.data(), Shape{B, N, 3});
  const nn::PointNetGraph graph = nn::build_pointnet_graph<float>(pos, cfg.pointnet, 11);
  nn::CphoiCondition<float> cond{
      CView<float>(tfm.data(), Shape{B, 4, 4}), pos, CView<float>(nrm.data(), Shape{B, N, 3}), &graph, {}};
  cond.text.tokens = View<float>(text.data(), Shape{B, L, cfg.text_feature_dim()});
  cond.text.pad.assign(B * L, 0);
  cond.text.batch = B;
  cond.text.len = L;

  Arena job_arena, arena;
  nn::CphoiMemory<float> mem;
  const auto te0 = Clock::now();
  net.encode_condition(mem, cond, nn::MemoryRows::guided(B), nn::RunMode{}, job_arena, /*record=*/true);
  const double encode_ms = std::chrono::duration<double, std::milli>(Clock::now() - te0).count();
  const nn::GuidedDenoiser<float> den(net, mem, a.guidance);

  std::vector<float> x0(B * P * F), d_xt(B * P * F);
  View<float> x0v(x0.data(), Shape{B, P, F}), dxv(d_xt.data(), Shape{B, P, F});
  CView<float> xtv(x_t.data(), Shape{B, P, F}), pv(prefix.data(), Shape{B, C, F}),
      cv(cot.data(), Shape{B, P, F});
  auto fwd_bwd = [&] {
    nn::ArenaScope scope(arena);
    nn::CphoiTape<float> tape;
    den.forward(x0v, xtv, pv, t, arena, &tape);
    den.backward(dxv, cv, tape, arena);
  };
  const Stats fb = time_ms(a.reps, fwd_bwd);
  const Stats fw = time_ms(a.reps, [&] { den.forward(x0v, xtv, pv, t, arena, nullptr); });
  fwd_bwd();  // leaves the results of one call in x0 and d_xt
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);  // before the file is written: the writer holds a copy of the weights
  // One DNO step's network work: the whole T-step chain forward and its backward to z, in both
  // activation modes, with the arena it needs; after peak_rss_mb, which stays one call's figure.
  const diffusion::Schedule schedule = diffusion::Schedule::cosine(cfg.diffusion_steps);
  nlohmann::json chain_json;
  std::vector<float> chain_out(B * P * F), chain_dz(B * P * F);  // z = x_t, loss = sum(cot * out)
  for (const auto mode : {diffusion::ChainActivations::Store, diffusion::ChainActivations::Recompute}) {
    Arena chain_arena;
    diffusion::DdimChain<float> chain(den, pv, schedule, mode, chain_arena);
    const Stats st = time_ms(std::max(1, a.reps / 5), [&] {
      chain.forward(View<float>(chain_out.data(), Shape{B, P, F}), xtv);
      chain.backward(View<float>(chain_dz.data(), Shape{B, P, F}), cv);
    });
    chain_json[mode == diffusion::ChainActivations::Store ? "store" : "recompute"] = {
        {"forward_backward_ms", st.median}, {"arena_high_water_mb", static_cast<double>(chain_arena.high_water()) / (1 << 20)}};
  }

  // Weights, inputs and results for the PyTorch side.
  nn::SafeTensorsWriter w;
  w.set_metadata("config", cfg.to_json());
  w.set_metadata("guidance", std::to_string(a.guidance));
  nn::add_params(w, params, "param.");
  w.add<float>("input.x_t", xtv);
  w.add<float>("input.prefix", pv);
  const int64_t tt = t;
  w.add<int64_t>("input.t", CView<int64_t>(&tt, Shape{1}));
  w.add<float>("input.tfm", cond.root_tfm);
  w.add<float>("input.points", pos);
  w.add<float>("input.text", cond.text.tokens);
  std::vector<float> obj_emb(B * N * cfg.pointnet.out_dim);
  for (int64_t i = 0; i < B * N; ++i)
    std::memcpy(obj_emb.data() + i * cfg.pointnet.out_dim,
                mem.point_features.data + i * mem.point_features.cols(),
                sizeof(float) * cfg.pointnet.out_dim);
  w.add<float>("input.obj_emb", CView<float>(obj_emb.data(), Shape{B, N, cfg.pointnet.out_dim}));
  w.add<float>("cotangent.x0", cv);
  w.add<float>("output.x0", x0v);
  w.add<float>("grad.input.x_t", dxv);
  w.add<float>("output.chain", CView<float>(chain_out.data(), Shape{B, P, F}));
  w.add<float>("grad.chain.z", CView<float>(chain_dz.data(), Shape{B, P, F}));
  w.write(a.out);

  const Flops fl = count_flops(cfg, 2.0 * B, static_cast<double>(L));
  const nlohmann::json j = {{"side", "ours"},
                            {"config", a.config},
                            {"threads", a.threads},
                            {"simd", Eigen::SimdInstructionSetsInUse()},
                            {"memory_tokens", 1 + mem.len},
                            {"fma_peak_gflops", measure_fma_peak_gflops(a.threads)},
                            {"encode_condition_ms", encode_ms},
                            {"forward_ms", fw.median},
                            {"forward_min_ms", fw.min},
                            {"forward_backward_ms", fb.median},
                            {"forward_backward_min_ms", fb.min},
                            {"chain_steps", cfg.diffusion_steps},
                            {"chain", chain_json},
                            {"gflop_forward", fl.fwd / 1e9},
                            {"gflop_backward", fl.bwd / 1e9},
                            {"gflops_forward_backward", (fl.fwd + fl.bwd) / (fb.median * 1e6)},
                            {"gemm", gemm_rates(cfg, a.reps)},
                            {"peak_rss_mb", static_cast<double>(ru.ru_maxrss) / 1024.0},
                            {"call_arena_high_water_mb", static_cast<double>(arena.high_water()) / (1 << 20)},
                            {"file", a.out}};
  std::printf("%s\n", j.dump().c_str());
  return 0;
}

}  // namespace
}  // namespace hoidini::tools

int main(int argc, char** argv) {
  try {
    return hoidini::tools::run(hoidini::tools::parse(argc, argv));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hoidini-bench: %s\n", e.what());
    return 1;
  }
}
