#include "train/trainer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <sstream>
#include <variant>

#include "diffusion/schedule.h"
#include "nn/atomic_file.h"
#include "nn/cphoi.h"
#include "nn/init.h"
#include "nn/model_file.h"
#include "nn/optim.h"
#include "nn/safetensors.h"
#include "repr/features.h"

namespace hoidini::train {

namespace {

using nlohmann::json;

constexpr const char* kCheckpointFormat = "hoidini-checkpoint";
constexpr int kCheckpointVersion = 1;
constexpr size_t kRecentLosses = 100;
constexpr int64_t kNormalizerChunk = 64;

// Independent random streams, one per purpose.
enum Stream : uint64_t { kInit = 1, kNormalizer, kValidation, kValidationGraph, kSample, kDropout, kGraph };

uint64_t stream_seed(uint64_t seed, Stream s, uint64_t a, uint64_t b = 0) {
  return nn::splitmix64(nn::splitmix64(nn::splitmix64(seed ^ nn::splitmix64(s)) ^ a) ^ b);
}

// for (i < n) f(i) on OpenMP threads; the first exception is rethrown after the loop (an exception
// must not leave a parallel region).
template <class F>
void parallel_for(int64_t n, F&& f) {
  std::exception_ptr error;
  std::mutex m;
#pragma omp parallel for schedule(dynamic, 1)
  for (int64_t i = 0; i < n; ++i) {
    try {
      f(i);
    } catch (...) {
      std::lock_guard<std::mutex> lock(m);
      if (!error) error = std::current_exception();
    }
  }
  if (error) std::rethrow_exception(error);
}

// The network inputs of a batch of windows.
struct Batch {
  int64_t size = 0;
  std::vector<float> x0, prefix, noise, x_t, tfm, points, normals;
  std::vector<int64_t> t;
  std::vector<uint8_t> dropped;
  std::vector<std::string> prompts;
  nn::PointNetGraph graph;

  void resize(int64_t b, const nn::CphoiConfig& c) {
    size = b;
    const int64_t D = c.n_feats;
    x0.resize(b * c.pred_len * D);
    noise.resize(x0.size());
    x_t.resize(x0.size());
    prefix.resize(b * c.context_len * D);
    tfm.resize(b * 16);
    points.resize(b * c.n_points * 3);
    normals.resize(points.size());
    t.resize(b);
    dropped.resize(b);
    prompts.resize(b);
  }
  nn::Shape pred_shape(const nn::CphoiConfig& c) const { return {size, c.pred_len, c.n_feats}; }
  nn::CView<float> x0_view(const nn::CphoiConfig& c) const { return {x0.data(), pred_shape(c)}; }
  nn::CView<float> x_t_view(const nn::CphoiConfig& c) const { return {x_t.data(), pred_shape(c)}; }
  nn::CView<float> prefix_view(const nn::CphoiConfig& c) const {
    return {prefix.data(), {size, c.context_len, c.n_feats}};
  }
  nn::CView<float> points_view(const nn::CphoiConfig& c) const {
    return {points.data(), {size, c.n_points, 3}};
  }
  nn::CView<float> normals_view(const nn::CphoiConfig& c) const {
    return {normals.data(), {size, c.n_points, 3}};
  }

  // Sample b from a window (normalised here) and its noise.
  void set(int64_t b, const Window& w, const repr::Normalizer& norm, const nn::CphoiConfig& c, nn::Rng& rng) {
    const int64_t D = c.n_feats, C = c.context_len, P = c.pred_len;
    std::vector<float> f(w.features.size());
    norm.normalize<float>(nn::View<float>(f.data(), {C + P, D}),
                          nn::CView<float>(w.features.data(), {C + P, D}));
    std::copy(f.begin(), f.begin() + C * D, prefix.begin() + b * C * D);
    std::copy(f.begin() + C * D, f.end(), x0.begin() + b * P * D);
    std::copy(w.root_tfm.begin(), w.root_tfm.end(), tfm.begin() + b * 16);
    std::copy(w.points.begin(), w.points.end(), points.begin() + b * c.n_points * 3);
    std::copy(w.normals.begin(), w.normals.end(), normals.begin() + b * c.n_points * 3);
    for (int64_t i = 0; i < P * D; ++i) noise[b * P * D + i] = static_cast<float>(rng.normal());
  }

  void noise_inputs(const diffusion::Schedule& sch, const nn::CphoiConfig& c) {
    const int64_t n = c.pred_len * c.n_feats;
    for (int64_t b = 0; b < size; ++b) {
      const nn::Shape s{c.pred_len, c.n_feats};
      sch.q_sample<float>(nn::View<float>(x_t.data() + b * n, s), nn::CView<float>(x0.data() + b * n, s),
                          t[b], nn::CView<float>(noise.data() + b * n, s));
    }
  }

  nn::CphoiCondition<float> condition(const nn::CphoiConfig& c, nn::TextEncoding<float> text) const {
    nn::CphoiCondition<float> cond;
    cond.root_tfm = nn::CView<float>(tfm.data(), {size, 4, 4});
    cond.points = points_view(c);
    cond.normals = normals_view(c);
    cond.graph = &graph;
    cond.text = std::move(text);
    return cond;
  }
};

// One table of (key, member) serves both directions of the options' JSON.
using OptionMember = std::variant<int64_t TrainOptions::*, double TrainOptions::*, uint64_t TrainOptions::*>;
struct OptionField {
  const char* key;
  OptionMember member;
};
const OptionField kOptionFields[] = {{"batch", &TrainOptions::batch},
                                     {"lr", &TrainOptions::lr},
                                     {"beta1", &TrainOptions::beta1},
                                     {"beta2", &TrainOptions::beta2},
                                     {"adam_eps", &TrainOptions::adam_eps},
                                     {"weight_decay", &TrainOptions::weight_decay},
                                     {"ema", &TrainOptions::ema},
                                     {"seed", &TrainOptions::seed},
                                     {"normalizer_windows", &TrainOptions::normalizer_windows},
                                     {"val_windows", &TrainOptions::val_windows},
                                     {"vocab_size", &TrainOptions::vocab_size}};

std::string format_double(double v) {
  char s[32];
  std::snprintf(s, sizeof s, "%.17g", v);
  return s;
}

}  // namespace

// ---- options ----

void TrainOptions::validate() const {
  HOI_CHECK(batch >= 1, "training: batch ", batch, " must be at least 1");
  HOI_CHECK(lr > 0 && std::isfinite(lr), "training: lr ", lr, " must be positive");
  HOI_CHECK(ema >= 0 && ema < 1, "training: EMA beta ", ema, " must be in [0, 1)");
  HOI_CHECK(normalizer_windows >= 2, "training: normalizer_windows must be at least 2");
  HOI_CHECK(val_windows >= 0, "training: val_windows must not be negative");
  HOI_CHECK(vocab_size >= 4, "training: vocab_size must hold the 4 special tokens");
  for (double p : {plane.prob, cloud.rotate_prob, cloud.jitter_prob})
    HOI_CHECK(p >= 0 && p <= 1, "training: augmentation probabilities must be in [0, 1]");
  HOI_CHECK(plane.max_shift >= 0 && cloud.jitter >= 0, "training: augmentation ranges must not be negative");
}

std::string TrainOptions::to_json() const {
  json j;
  for (const auto& f : kOptionFields) std::visit([&](auto m) { j[f.key] = this->*m; }, f.member);
  j["plane_prob"] = plane.prob;
  j["plane_max_shift"] = plane.max_shift;
  j["cloud_rotate_prob"] = cloud.rotate_prob;
  j["cloud_jitter_prob"] = cloud.jitter_prob;
  j["cloud_jitter"] = cloud.jitter;
  return j.dump();
}

TrainOptions TrainOptions::from_json(const std::string& s) {
  json j;
  try {
    j = json::parse(s);
  } catch (const json::exception& e) {
    HOI_FAIL("training options are not valid JSON (", e.what(), ")");
  }
  HOI_CHECK(j.is_object(), "training options are not a JSON object");
  TrainOptions o;
  auto number = [&](const char* key) -> const json& {
    const auto it = j.find(key);
    HOI_CHECK(it != j.end() && it->is_number(), "training options: missing or non-numeric '", key, "'");
    return *it;
  };
  for (const auto& f : kOptionFields) std::visit([&](auto m) { number(f.key).get_to(o.*m); }, f.member);
  o.plane.prob = number("plane_prob");
  o.plane.max_shift = number("plane_max_shift");
  o.cloud.rotate_prob = number("cloud_rotate_prob");
  o.cloud.jitter_prob = number("cloud_jitter_prob");
  o.cloud.jitter = number("cloud_jitter");
  o.validate();
  return o;
}

// ---- state ----

struct Trainer::State {
  TrainingData data;
  nn::CphoiConfig cfg;
  TrainOptions opt;
  diffusion::Schedule schedule;
  WindowOptions window;
  data::WindowSampler sampler;
  std::optional<repr::Normalizer> norm;
  nn::ParamStore<float> params;
  nn::GradStore<float> grads;
  nn::AdamW<float> adam;
  std::unique_ptr<nn::Ema<float>> ema;
  std::unique_ptr<nn::Cphoi<float>> net, ema_net;
  int64_t step = 0;
  double seconds = 0;
  // A fine-tune's starting model: its file name, steps and seconds (zero for a run from scratch).
  std::string init_model;
  int64_t prior_steps = 0;
  double prior_seconds = 0;
  int64_t refit_features = 0;  // FineTuneOverrides::refit_unseen's count
  std::vector<double> recent;  // the last kRecentLosses training losses, oldest first
  std::optional<Validation> last_val;
  Batch batch;
  std::vector<float> pred, d_pred;
  std::vector<Batch> val;
  double baseline = std::numeric_limits<double>::quiet_NaN();
  nn::Arena arena;

  State(TrainingData d, nn::CphoiConfig c, const TrainOptions& o)
      : data(std::move(d)),
        cfg(std::move(c)),
        opt(o),
        schedule(diffusion::Schedule::cosine(cfg.diffusion_steps)),
        window{cfg.frames(), cfg.n_points, true, o.plane, o.cloud},
        sampler(sequence_frames(data.train()), cfg.frames()),
        params(nn::cphoi_layout(cfg)),
        grads(params.layout()),
        adam(params.layout(), {o.lr, o.beta1, o.beta2, o.adam_eps, o.weight_decay}) {}

  // A released model file's config, weights and normaliser on `d` (finish_setup still to come).
  static std::unique_ptr<State> from_model(nn::ModelFile& model, TrainingData d, const TrainOptions& o) {
    o.validate();
    auto st = std::make_unique<State>(std::move(d), std::move(model.config), o);
    st->check_trainable();
    nn::load_params(model.file, st->params, nn::kNonParameterPrefixes);
    st->norm = repr::Normalizer::read(model.file);
    return st;
  }

  static std::vector<int64_t> sequence_frames(const std::vector<data::Sequence>& seqs) {
    std::vector<int64_t> f;
    for (const auto& s : seqs) f.push_back(s.frames());
    return f;
  }

  // After the weights (and the normaliser) are in place.
  void finish_setup() {
    if (!ema) ema = std::make_unique<nn::Ema<float>>(params, opt.ema);
    net = std::make_unique<nn::Cphoi<float>>(cfg, params, &grads);
    ema_net = std::make_unique<nn::Cphoi<float>>(cfg, ema->params(), nullptr);
    batch.resize(opt.batch, cfg);
    pred.resize(batch.x0.size());
    d_pred.resize(batch.x0.size());
    prepare_validation();
  }

  void fit_normalizer() {
    repr::NormalizerStats stats;
    const int64_t C = cfg.context_len, P = cfg.pred_len, D = cfg.n_feats;
    std::vector<Window> chunk;
    for (int64_t first = 0; first < opt.normalizer_windows; first += kNormalizerChunk) {
      const int64_t n = std::min(kNormalizerChunk, opt.normalizer_windows - first);
      chunk.assign(n, Window{});
      parallel_for(n, [&](int64_t i) {
        nn::Rng rng(stream_seed(opt.seed, kNormalizer, first + i));
        const auto pick = sampler.sample(rng);
        chunk[i] = make_window(data, data.train()[pick.sequence], pick.start, window, rng, false);
      });
      // Added in window order, so the statistics do not depend on the thread count.
      for (const Window& w : chunk) stats.add(nn::CView<float>(w.features.data() + C * D, {P, D}));
    }
    norm = stats.finish(repr::NormalizerStats::Constant::Frozen);
  }

  // FineTuneOverrides::refit_unseen: the loaded normaliser's frozen features that vary in this data
  // take this data's statistics, and poseEmbedding's columns for them are zeroed (they only ever
  // saw noise there), before the EMA copies the weights.
  void refit_unseen_features() {
    const repr::Normalizer loaded = *norm;
    fit_normalizer();
    std::vector<float> mean = loaded.mean(), sd = loaded.stddev();
    const nn::View<float> w = params.get("input_process.poseEmbedding.weight");  // [d, 721]
    for (int64_t j = 0; j < cfg.n_feats; ++j) {
      if (!repr::frozen_std(loaded.stddev()[j]) || repr::frozen_std(norm->stddev()[j])) continue;
      mean[j] = norm->mean()[j], sd[j] = norm->stddev()[j];
      for (int64_t r = 0; r < w.shape[0]; ++r) w.data[r * cfg.n_feats + j] = 0;
      ++refit_features;
    }
    norm = repr::Normalizer(std::move(mean), std::move(sd));
  }

  void prepare_validation() {
    val.clear();
    std::vector<int64_t> frames = sequence_frames(data.val());
    int64_t total = 0;
    for (int64_t f : frames) total += std::max<int64_t>(0, f - cfg.frames() + 1);
    if (total == 0 || opt.val_windows == 0 || cfg.context_len == 0) return;
    const data::WindowSampler vs(frames, cfg.frames());
    const int64_t K = std::min(opt.val_windows, total);
    WindowOptions plain = window;
    plain.augment = false;
    double base = 0;
    for (int64_t first = 0; first < K; first += opt.batch) {
      Batch& b = val.emplace_back();
      b.resize(std::min(opt.batch, K - first), cfg);
      parallel_for(b.size, [&](int64_t i) {
        nn::Rng rng(stream_seed(opt.seed, kValidation, first + i));
        const auto pick = vs.sample(rng);
        const data::Sequence& s = data.val()[pick.sequence];
        const Window w = make_window(data, s, pick.start, plain, rng);
        b.set(i, w, *norm, cfg, rng);
        b.t[i] = (first + i) % cfg.diffusion_steps;  // every timestep equally represented
        b.prompts[i] = s.prompt;
      });
      b.noise_inputs(schedule, cfg);
      b.graph = nn::build_pointnet_graph<float>(b.points_view(cfg), cfg.pointnet,
                                                stream_seed(opt.seed, kValidationGraph, first));
      base += repeat_last_loss(b) * static_cast<double>(b.size);
    }
    baseline = base / static_cast<double>(K);
  }

  int64_t validation_windows() const {
    int64_t n = 0;
    for (const Batch& b : val) n += b.size;
    return n;
  }

  // Sum over the batch of the per-sample MSE of "every predicted frame = the last prefix frame".
  double repeat_last_loss(const Batch& b) const {
    const int64_t C = cfg.context_len, P = cfg.pred_len, D = cfg.n_feats;
    std::vector<float> guess(b.x0.size());
    for (int64_t s = 0; s < b.size; ++s)
      for (int64_t p = 0; p < P; ++p)
        std::copy_n(b.prefix.begin() + (s * C + C - 1) * D, D, guess.begin() + (s * P + p) * D);
    std::vector<double> loss(b.size);
    diffusion::x0_loss<float>(loss, nn::CView<float>(guess.data(), b.pred_shape(cfg)), b.x0_view(cfg));
    double sum = 0;
    for (double l : loss) sum += l;
    return sum / static_cast<double>(b.size);
  }

  double evaluate(nn::Cphoi<float>& model) {
    if (val.empty()) return std::numeric_limits<double>::quiet_NaN();
    const nn::RunMode eval{};
    double sum = 0;
    int64_t n = 0;
    for (const Batch& b : val) {
      arena.clear();
      nn::CphoiMemory<float> mem;
      model.encode_condition(mem,
                             b.condition(cfg, model.text_encoder()->encode(b.prompts, eval, arena, false)),
                             nn::MemoryRows::plain(b.size), eval, arena, false);
      model.forward(nn::View<float>(pred.data(), b.pred_shape(cfg)), b.x_t_view(cfg), b.prefix_view(cfg),
                    b.t.data(), mem, eval, arena, nullptr);
      std::vector<double> loss(b.size);
      diffusion::x0_loss<float>(loss, nn::CView<float>(pred.data(), b.pred_shape(cfg)), b.x0_view(cfg));
      for (double l : loss) sum += l;
      n += b.size;
    }
    arena.clear();
    return sum / static_cast<double>(n);
  }

  double train_step() {
    const int64_t s = step, B = opt.batch;
    Batch& b = batch;
    parallel_for(B, [&](int64_t i) {
      nn::Rng rng(stream_seed(opt.seed, kSample, s, i));
      const auto pick = sampler.sample(rng);
      const data::Sequence& seq = data.train()[pick.sequence];
      const Window w = make_window(data, seq, pick.start, window, rng);
      b.t[i] = rng.uniform_int(cfg.diffusion_steps);
      b.dropped[i] = rng.uniform() < cfg.cond_mask_prob;
      b.prompts[i] = seq.prompt;
      b.set(i, w, *norm, cfg, rng);
    });
    b.noise_inputs(schedule, cfg);
    b.graph =
        nn::build_pointnet_graph<float>(b.points_view(cfg), cfg.pointnet, stream_seed(opt.seed, kGraph, s));

    arena.clear();
    grads.zero();
    const nn::RunMode mode{true, stream_seed(opt.seed, kDropout, s)};
    nn::CphoiMemory<float> mem;
    net->encode_condition(mem,
                          b.condition(cfg, net->text_encoder()->encode(b.prompts, mode.sub(1), arena, true)),
                          nn::MemoryRows::text_dropout(b.dropped), mode.sub(2), arena, true);
    nn::CphoiTape<float> tape;
    const nn::View<float> pv(pred.data(), b.pred_shape(cfg));
    net->forward(pv, b.x_t_view(cfg), b.prefix_view(cfg), b.t.data(), mem, mode.sub(3), arena, &tape);
    std::vector<double> loss(B);
    diffusion::x0_loss<float>(loss, pv, b.x0_view(cfg));
    const std::vector<double> d_loss(B, 1.0 / static_cast<double>(B));  // the batch mean
    const nn::View<float> dv(d_pred.data(), pv.shape);
    diffusion::x0_loss_backward<float>(dv, pv, b.x0_view(cfg), d_loss);
    net->backward({}, dv, mem, tape, true, arena);
    net->backward_condition(mem, arena);
    adam.step(params, grads);
    ema->update(params);
    ++step;

    double mean = 0;
    for (double l : loss) mean += l;
    mean /= static_cast<double>(B);
    if (recent.size() == kRecentLosses) recent.erase(recent.begin());
    recent.push_back(mean);
    return mean;
  }

  void check_trainable() const {
    HOI_CHECK(cfg.n_feats == repr::kFeatureDim, "training: the model has ", cfg.n_feats,
              " features per frame; the representation has ", repr::kFeatureDim);
    HOI_CHECK(cfg.text_encoder == "compact",
              "training: the model's text encoder must be 'compact' (external text features are not "
              "trainable here)");
    HOI_CHECK(cfg.context_len >= 1, "training: context_len must be at least 1 (the prefix is the condition)");
  }
};

Trainer::Trainer(std::unique_ptr<State> s) : s_(std::move(s)) {}
Trainer::~Trainer() = default;

std::unique_ptr<Trainer> Trainer::create(TrainingData data, nn::CphoiConfig model, const TrainOptions& o) {
  o.validate();
  std::vector<std::string> prompts;
  for (const auto& s : data.train()) prompts.push_back(s.prompt);
  model.compact_text.vocab = nn::WordTokenizer::build_vocab(prompts, static_cast<size_t>(o.vocab_size));
  model.validate();
  auto st = std::make_unique<State>(std::move(data), std::move(model), o);
  st->check_trainable();
  nn::init_default(st->params, stream_seed(o.seed, kInit, 0));
  st->fit_normalizer();
  st->finish_setup();
  return std::unique_ptr<Trainer>(new Trainer(std::move(st)));
}

std::unique_ptr<Trainer> Trainer::resume(const std::string& path, TrainingData data) {
  const nn::SafeTensorsFile f = nn::SafeTensorsFile::read(path);
  const auto& meta = f.metadata();
  auto get = [&](const char* key) -> const std::string& {
    const auto it = meta.find(key);
    HOI_CHECK(it != meta.end(), path, ": not a training checkpoint (metadata '", key, "' is missing)");
    return it->second;
  };
  HOI_CHECK(get("format") == kCheckpointFormat, path, ": not a training checkpoint (format '", get("format"),
            "', expected '", kCheckpointFormat, "')");
  HOI_CHECK(get("format_version") == std::to_string(kCheckpointVersion), path, ": checkpoint version ",
            get("format_version"), " is not supported (this build reads ", kCheckpointVersion, ")");
  HOI_CHECK(get("data_fingerprint") == data.fingerprint(), path, ": trained on data with fingerprint ",
            get("data_fingerprint"), ", but ", data.dir(), " has ", data.fingerprint());
  nn::CphoiConfig cfg;
  TrainOptions opt;
  try {
    cfg = nn::CphoiConfig::from_json(get("model_config"));
    for (const auto& w : json::parse(get("vocab"))) cfg.compact_text.vocab.push_back(w.get<std::string>());
    cfg.validate();
    opt = TrainOptions::from_json(get("train_options"));
  } catch (const json::exception& e) {
    HOI_FAIL(path, ": broken metadata (", e.what(), ")");
  } catch (const Error& e) {
    HOI_FAIL(path, ": ", e.what());
  }
  auto st = std::make_unique<State>(std::move(data), std::move(cfg), opt);
  st->check_trainable();
  nn::load_params(f, st->params, {}, "params.");
  st->ema = std::make_unique<nn::Ema<float>>(st->params, opt.ema);
  nn::load_params(f, st->ema->params(), {}, "ema.");
  st->adam.load_state(f, "adam.");
  st->norm = repr::Normalizer::read(f);
  st->step = std::stoll(get("step"));
  HOI_CHECK(st->step == st->adam.steps(), path, ": step ", st->step, " disagrees with the optimiser's ",
            st->adam.steps());
  st->seconds = std::stod(get("seconds"));
  if (meta.count("init_model")) {  // a fine-tune's lineage
    st->init_model = get("init_model");
    st->prior_steps = std::stoll(get("prior_steps"));
    st->prior_seconds = std::stod(get("prior_seconds"));
    if (meta.count("refit_features")) st->refit_features = std::stoll(get("refit_features"));
  }
  st->recent = f.values<double>("train.recent_losses");
  if (f.find("train.last_validation")) {
    const auto v = f.values<double>("train.last_validation");
    HOI_CHECK(v.size() == 2, path, ": train.last_validation must hold 2 values");
    st->last_val = Validation{v[0], v[1]};
  }
  st->finish_setup();
  return std::unique_ptr<Trainer>(new Trainer(std::move(st)));
}

std::unique_ptr<Trainer> Trainer::fine_tune(const std::string& path, TrainingData data,
                                            const FineTuneOverrides& overrides) {
  nn::ModelFile model = nn::read_model(path);
  const auto recorded = model.metadata.find("train_options");
  HOI_CHECK(recorded != model.metadata.end(), path,
            ": the model records no training options to continue from");
  TrainOptions o;
  try {
    o = TrainOptions::from_json(recorded->second);
  } catch (const Error& e) {
    HOI_FAIL(path, ": ", e.what());
  }
  o.seed = overrides.seed.value_or(o.seed + 1);
  o.batch = overrides.batch.value_or(o.batch);
  o.lr = overrides.lr.value_or(o.lr);
  auto st = State::from_model(model, std::move(data), o);
  st->init_model = std::filesystem::path(path).filename().string();
  const auto number = [&](const char* key) {
    const auto it = model.metadata.find(key);
    HOI_CHECK(it != model.metadata.end(), path, ": the model's provenance has no '", key, "'");
    return it->second;
  };
  try {
    st->prior_steps = std::stoll(number("trained_steps"));
    st->prior_seconds = std::stod(number("train_seconds"));
  } catch (const std::logic_error&) {
    HOI_FAIL(path, ": the model's trained_steps or train_seconds is not a number");
  }
  if (overrides.refit_unseen) st->refit_unseen_features();
  st->finish_setup();
  return std::unique_ptr<Trainer>(new Trainer(std::move(st)));
}

ModelScore Trainer::score_model(const std::string& path, TrainingData data, const TrainOptions& o) {
  nn::ModelFile model = nn::read_model(path);
  auto st = State::from_model(model, std::move(data), o);
  st->finish_setup();
  HOI_CHECK(!st->val.empty(), st->data.dir(), ": the val split has no window of ", st->cfg.frames(),
            " frames to score ", path, " on");
  return {st->evaluate(*st->net), st->baseline, st->validation_windows()};
}

double Trainer::step() {
  return s_->train_step();
}
int64_t Trainer::steps_done() const {
  return s_->step;
}
int64_t Trainer::refit_features() const {
  return s_->refit_features;
}

int64_t Trainer::prior_steps() const {
  return s_->prior_steps;
}
bool Trainer::has_validation() const {
  return !s_->val.empty();
}
int64_t Trainer::validation_windows() const {
  return s_->validation_windows();
}
Validation Trainer::validate() {
  s_->last_val = Validation{s_->evaluate(*s_->net), s_->evaluate(*s_->ema_net)};
  return *s_->last_val;
}
double Trainer::baseline() const {
  return s_->baseline;
}
const nn::CphoiConfig& Trainer::model_config() const {
  return s_->cfg;
}
const TrainOptions& Trainer::options() const {
  return s_->opt;
}
const repr::Normalizer& Trainer::normalizer() const {
  return *s_->norm;
}
const nn::ParamStore<float>& Trainer::params() const {
  return s_->params;
}
const nn::ParamStore<float>& Trainer::ema_params() const {
  return s_->ema->params();
}
const TrainingData& Trainer::data() const {
  return s_->data;
}
double Trainer::seconds() const {
  return s_->seconds;
}
void Trainer::add_seconds(double s) {
  s_->seconds += s;
}
double Trainer::recent_train_loss() const {
  if (s_->recent.empty()) return std::numeric_limits<double>::quiet_NaN();
  double sum = 0;
  for (double l : s_->recent) sum += l;
  return sum / static_cast<double>(s_->recent.size());
}

void Trainer::save_checkpoint(const std::string& path) const {
  const State& s = *s_;
  nn::SafeTensorsWriter w;
  w.set_metadata("format", kCheckpointFormat);
  w.set_metadata("format_version", std::to_string(kCheckpointVersion));
  w.set_metadata("model_config", s.cfg.to_json());
  w.set_metadata("vocab", json(s.cfg.compact_text.vocab).dump());
  w.set_metadata("train_options", s.opt.to_json());
  w.set_metadata("data_fingerprint", s.data.fingerprint());
  w.set_metadata("step", std::to_string(s.step));
  w.set_metadata("seconds", format_double(s.seconds));
  if (!s.init_model.empty()) {
    w.set_metadata("init_model", s.init_model);
    w.set_metadata("prior_steps", std::to_string(s.prior_steps));
    w.set_metadata("prior_seconds", format_double(s.prior_seconds));
    if (s.refit_features > 0) w.set_metadata("refit_features", std::to_string(s.refit_features));
  }
  // The RNG state: every stream is a function of (seed, step), both stored above.
  w.set_metadata("rng", "counter-based streams of train_options.seed and step");
  nn::add_params(w, s.params, "params.");
  nn::add_params(w, s.ema->params(), "ema.");
  s.adam.save_state(w, "adam.");
  s.norm->write_to(w);
  w.add<double>("train.recent_losses",
                nn::CView<double>(s.recent.data(), {static_cast<int64_t>(s.recent.size())}));
  if (s.last_val) {
    const double v[2] = {s.last_val->live, s.last_val->ema};
    w.add<double>("train.last_validation", nn::CView<double>(v, {2}));
  }
  w.write(path);
}

void Trainer::write_model(const std::string& path) const {
  const State& s = *s_;
  nn::SafeTensorsWriter w;
  s.norm->write_to(w);
  std::map<std::string, std::string> prov = {{"trained_steps", std::to_string(s.prior_steps + s.step)},
                                             {"data_fingerprint", s.data.fingerprint()},
                                             {"train_options", s.opt.to_json()},
                                             {"train_seconds", format_double(s.prior_seconds + s.seconds)},
                                             {"weights", "ema"},
                                             {"final_train_loss", format_double(recent_train_loss())}};
  if (!s.init_model.empty()) {
    prov["init_model"] = s.init_model;
    prov["init_trained_steps"] = std::to_string(s.prior_steps);
    if (s.refit_features > 0) prov["init_refit_features"] = std::to_string(s.refit_features);
  }
  if (!s.val.empty()) prov["val_baseline_repeat_last"] = format_double(s.baseline);
  if (s.last_val) {
    prov["final_val_loss"] = format_double(s.last_val->live);
    prov["final_val_loss_ema"] = format_double(s.last_val->ema);
  }
  nn::write_model(path, s.cfg, s.ema->params(), prov, std::move(w));
}

// ---- the loop ----

namespace {

constexpr const char* kLogHeader = "step,train_loss,val_loss,val_loss_ema,val_baseline,lr,seconds";

// A fresh log gets its header; a resumed one keeps the rows up to `step` (a checkpoint older than
// the log's end is continued from its own step) and is appended to.
void open_log(const std::string& path, int64_t step) {
  std::string kept = std::string(kLogHeader) + "\n";
  if (step > 0 && std::filesystem::exists(path)) {
    std::ifstream in(path);
    std::string line;
    std::getline(in, line);
    HOI_CHECK(line == kLogHeader, path, ": not a training log (header '", line, "')");
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      if (std::stoll(line.substr(0, line.find(','))) > step) break;
      kept += line + "\n";
    }
  }
  nn::write_file_atomically(path, [&](std::ostream& o) { o << kept; });
}

std::string num(double v) {
  if (std::isnan(v)) return "";
  char s[32];
  std::snprintf(s, sizeof s, "%.8g", v);
  return s;
}

}  // namespace

bool run_training(Trainer& tr, const RunOptions& o) {
  HOI_CHECK(!o.checkpoint.empty(), "training: a checkpoint path is required");
  HOI_CHECK(o.steps >= tr.steps_done(), "training: the checkpoint is at step ", tr.steps_done(),
            ", beyond the requested ", o.steps, " steps");
  HOI_CHECK(o.val_every >= 0 && o.checkpoint_every >= 0, "training: intervals must not be negative");
  auto say = [&](const std::string& m) {
    if (o.on_message) o.on_message(m);
  };
  std::ofstream log;
  if (!o.log.empty()) {
    open_log(o.log, tr.steps_done());
    log.open(o.log, std::ios::app);
    HOI_CHECK(log, o.log, ": cannot append to the log");
  }
  if (tr.has_validation()) {
    std::ostringstream m;
    m << "validation: " << tr.validation_windows() << " windows; baseline (repeat the last prefix frame) "
      << num(tr.baseline());
    say(m.str());
  } else {
    say("validation: the val split has no window of " + std::to_string(tr.model_config().frames()) +
        " frames; no validation loss");
  }
  using Clock = std::chrono::steady_clock;
  const int64_t first = tr.steps_done();
  double run_seconds = 0, last_val = -1;
  bool stopped = false;
  while (tr.steps_done() < o.steps && !stopped) {
    const auto t0 = Clock::now();
    const double loss = tr.step();
    const int64_t step = tr.steps_done();
    const bool last = step == o.steps;
    Validation v{std::nan(""), std::nan("")};
    const bool do_val = tr.has_validation() && ((o.val_every > 0 && step % o.val_every == 0) || last);
    if (do_val) v = tr.validate();
    const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
    tr.add_seconds(dt);
    run_seconds += dt;
    if (do_val) last_val = v.live;
    if (log) {
      log << step << ',' << num(loss) << ',' << num(v.live) << ',' << num(v.ema) << ','
          << (do_val ? num(tr.baseline()) : "") << ',' << num(tr.options().lr) << ',' << num(tr.seconds())
          << '\n';
      log.flush();
    }
    stopped = o.should_stop && o.should_stop();
    if (last || stopped || (o.checkpoint_every > 0 && step % o.checkpoint_every == 0))
      tr.save_checkpoint(o.checkpoint);
    if (o.on_step)
      o.on_step({step, o.steps, loss, last_val, dt, run_seconds / static_cast<double>(step - first)});
  }
  if (tr.steps_done() < o.steps) {
    say("stopped at step " + std::to_string(tr.steps_done()) + "; checkpoint " + o.checkpoint);
    return false;
  }
  if (!o.model.empty()) {
    tr.write_model(o.model);
    say("model written to " + o.model);
  }
  return true;
}

}  // namespace hoidini::train
