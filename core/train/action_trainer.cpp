#include "train/action_trainer.h"

#include <algorithm>
#include <cmath>

#include "eval/action_features.h"
#include "eval/realism.h"
#include "nn/init.h"
#include "nn/optim.h"
#include "nn/rng.h"

namespace hoidini::train {

using eval::ActionClassifier;
using eval::kActionFeatures;

ActionExample action_example(const data::Sequence& s, int64_t label) {
  const int64_t F = s.frames();
  return {eval::action_features(s.joints.data(), s.object_rot.data(), s.object_trans.data(), F, s.fps), F,
          label};
}

void ActionTrainOptions::validate() const {
  HOI_CHECK(steps > 0, "action classifier training: 'steps' must be > 0");
  HOI_CHECK(batch > 0, "action classifier training: 'batch' must be > 0");
  HOI_CHECK(lr > 0 && std::isfinite(lr), "action classifier training: 'lr' must be > 0");
  HOI_CHECK(weight_decay >= 0, "action classifier training: 'weight_decay' must be >= 0");
  HOI_CHECK(crop >= 0 && crop < 0.5, "action classifier training: 'crop' must be in [0, 0.5)");
}

namespace {

// Mean and std of every feature over every frame of the examples.
void feature_moments(const std::vector<ActionExample>& xs, std::vector<float>& mean, std::vector<float>& sd) {
  const int64_t D = kActionFeatures;
  std::vector<double> s(D, 0.0), s2(D, 0.0);
  double n = 0;
  for (const ActionExample& e : xs) {
    for (int64_t f = 0; f < e.frames; ++f)
      for (int64_t k = 0; k < D; ++k) {
        const double v = e.features[f * D + k];
        s[k] += v, s2[k] += v * v;
      }
    n += double(e.frames);
  }
  mean.resize(D), sd.resize(D);
  for (int64_t k = 0; k < D; ++k) {
    mean[k] = float(s[k] / n);
    sd[k] = float(std::sqrt(std::max(0.0, s2[k] / n - (s[k] / n) * (s[k] / n))));
  }
}

// One training draw: a random crop of example e (at least `segments` frames), normalised by mean
// and sd, into x; returns its frame count.
int64_t draw(const ActionExample& e, const std::vector<float>& mean, const std::vector<float>& sd,
             int64_t segments, double crop, nn::Rng& rng, std::vector<float>& x) {
  const int64_t D = kActionFeatures, F = e.frames, S = segments;
  const int64_t cut = int64_t(crop * double(F));
  int64_t a = cut > 0 ? rng.uniform_int(cut + 1) : 0, b = F - (cut > 0 ? rng.uniform_int(cut + 1) : 0);
  if (b - a < S) a = 0, b = F;
  x.resize((b - a) * D);
  for (int64_t f = a; f < b; ++f)
    for (int64_t k = 0; k < D; ++k) x[(f - a) * D + k] = (e.features[f * D + k] - mean[k]) / sd[k];
  return b - a;
}

// The held-out examples' accuracy and embedding statistics.
eval::RealEmbeddings measure_held_out(const ActionClassifier& c, const std::vector<ActionExample>& held_out) {
  eval::RealEmbeddings r;
  if (held_out.empty()) return r;
  std::vector<float> emb;
  r.accuracy = recognition_accuracy(c, held_out, &emb);
  const int64_t E = c.config().embed, n = int64_t(held_out.size());
  r.stats = eval::embedding_stats(emb, n, E);
  std::vector<int64_t> labels;
  for (const ActionExample& e : held_out) labels.push_back(e.label);
  r.diversity = eval::mean_pair_distance(emb, n, E);
  r.multimodality = eval::multimodality(emb, labels, E);
  return r;
}

}  // namespace

ActionClassifier train_action_classifier(const std::vector<ActionExample>& train,
                                         const std::vector<ActionExample>& held_out,
                                         std::vector<std::string> classes, const ActionTrainOptions& options,
                                         const ActionProgress& progress, int64_t every) {
  options.validate();
  HOI_CHECK(!train.empty(), "action classifier training: no training sequences");
  nn::ActionNetConfig net = options.net;
  net.in = kActionFeatures;
  net.classes = int64_t(classes.size());
  for (const auto* set : {&train, &held_out})
    for (const ActionExample& e : *set)
      HOI_CHECK(e.label >= 0 && e.label < net.classes && e.frames >= net.segments &&
                    int64_t(e.features.size()) == e.frames * kActionFeatures,
                "action classifier training: an example with label ", e.label, " and ", e.frames,
                " frames does not fit ", net.classes, " classes and ", net.segments, " segments");
  HOI_CHECK(every > 0, "action classifier training: the progress interval must be > 0, got ", every);
  std::vector<float> mean, sd;
  feature_moments(train, mean, sd);
  for (float& s : sd) s = std::max(s, ActionClassifier::kMinStd);  // as the classifier will read them
  nn::ParamStore<float> params(eval::action_net_layout(net));
  nn::init_default(params, options.seed);

  nn::GradStore<float> grads(params.layout());
  const auto w = nn::bind_action_net(nn::Binder<float>(&params), net);
  const auto dw = nn::bind_action_net(nn::Binder<float>(&grads), net);
  nn::AdamW<float> adam(params.layout(), {options.lr, 0.9, 0.999, 1e-8, options.weight_decay});
  nn::Arena arena;
  std::vector<float> x, probs(net.classes), dlogits(net.classes);
  for (int64_t step = 0; step < options.steps; ++step) {
    nn::Rng rng(nn::splitmix64(nn::splitmix64(options.seed ^ 0x616374696f6eull) ^ uint64_t(step)));
    grads.zero();
    double loss = 0;
    for (int64_t i = 0; i < options.batch; ++i) {
      const ActionExample& e = train[rng.uniform_int(int64_t(train.size()))];
      const int64_t F = draw(e, mean, sd, net.segments, options.crop, rng, x);
      const nn::Arena::Mark mark = arena.mark();
      auto tape = nn::ActionNetTape<float>::alloc(arena, F, net);
      const nn::CView<float> xv(x.data(), {F, kActionFeatures});
      nn::action_net_forward<float>(xv, w, net, tape);
      loss += nn::softmax_cross_entropy<float>(tape.logits.data, net.classes, e.label, probs.data(),
                                               dlogits.data(), 1.f / float(options.batch));
      nn::action_net_backward<float>(dw, nn::CView<float>(dlogits.data(), {net.classes}), {}, xv, w, net,
                                     tape, arena);
      arena.reset(mark);
    }
    adam.step(params, grads);
    if (progress && ((step + 1) % every == 0 || step + 1 == options.steps))
      progress(step + 1, loss / double(options.batch));
  }
  ActionClassifier c(net, std::move(params), std::move(mean), std::move(sd), std::move(classes));
  c.set_real(measure_held_out(c, held_out));
  c.provenance()["steps"] = std::to_string(options.steps);
  return c;
}

double recognition_accuracy(const ActionClassifier& c, const std::vector<ActionExample>& examples,
                            std::vector<float>* embeddings) {
  if (embeddings) embeddings->clear();
  if (examples.empty()) return 0;
  int64_t right = 0;
  for (const ActionExample& e : examples) {
    const eval::ActionRecognition r = c.recognise(e.features.data(), e.frames);
    right += r.action == e.label;
    if (embeddings) embeddings->insert(embeddings->end(), r.embedding.begin(), r.embedding.end());
  }
  return double(right) / double(examples.size());
}

}  // namespace hoidini::train
