#include "dno/pipeline.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "body/skeleton.h"
#include "dno/unheld_grasp.h"
#include "nn/rng.h"
#include "repr/features.h"

namespace hoidini::dno {

namespace {

constexpr int64_t D = repr::kFeatureDim;
using Clock = std::chrono::steady_clock;

struct ModeName {
  Mode mode;
  const char* name;
};
constexpr ModeName kModeNames[] = {{Mode::Hoidini, "hoidini"},
                                   {Mode::InferenceOnly, "inference_only"},
                                   {Mode::Phase2Only, "phase2_only"},
                                   {Mode::SinglePhase, "single_phase"},
                                   {Mode::NnContacts, "nn_contacts"},
                                   {Mode::ClassifierGuidance, "classifier_guidance"}};

// A stream key per phase name (FNV-1a), so each phase's perturbation and padding draws differ.
uint64_t phase_key(Phase phase) {
  uint64_t h = 0xcbf29ce484222325ull;
  for (const char* c = phase_name(phase); *c; ++c) h = (h ^ static_cast<unsigned char>(*c)) * 0x100000001b3ull;
  return h;
}

// Runs the rollouts of one job with the samplers of its modes.
class Pipeline {
 public:
  Pipeline(diffusion::CphoiSegmentModel<float>& model, const diffusion::Schedule& schedule,
           const repr::Normalizer& normalizer, const LossScene& scene, CView<float> prefix, CView<float> decode_tfm,
           int64_t n_frames, uint64_t seed, const PipelineOptions& options, const PipelineHooks& hooks,
           PipelineResult& result)
      : model_(model),
        schedule_(schedule),
        normalizer_(normalizer),
        scene_(scene),
        prefix_(prefix),
        decode_tfm_(decode_tfm),
        seed_(seed),
        options_(options),
        hooks_(hooks),
        result_(result) {
    rollout_.n_frames = n_frames;
    rollout_.seed = seed;
    rollout_.hooks.cancelled = hooks.cancelled;
    // Plain sampling reports its denoiser steps (not logged: there is no loss).
    if (hooks.progress)
      rollout_.hooks.progress = [this](int64_t segment, int64_t step, int64_t total) {
        hooks_.progress({Phase::Sampling, segment, segments(), step, total, 0.0, {}, {}, {}, {}});
      };
  }

  // Per sample the first of options_.candidates() noise candidates whose plain sample has a contact
  // label on in its generated frames (candidate 0 when none has); the rollouts report no progress.
  void choose_noise(int64_t B, int64_t prefix_frames) {
    std::vector<uint64_t> seeds(B, seed_);
    std::vector<int64_t> tried(B, 1);
    std::vector<bool> found(B, false);
    const int64_t N = options_.candidates(), A = body::kAnchors;
    diffusion::RolloutOptions quiet = rollout_;
    quiet.hooks.progress = nullptr;
    for (int64_t c = 0; c < N; ++c) {
      for (int64_t b = 0; b < B; ++b)
        if (!found[b]) seeds[b] = candidate_seed(seed_, c), tried[b] = c + 1;
      quiet.sample_seeds = seeds;
      const diffusion::Rollout<float> r =
          diffusion::rollout<float>(model_, schedule_, normalizer_, prefix_, decode_tfm_, quiet, {});
      const ContactPlan plan =
          plan_from_features(CView<float>(r.features.data(), {B, r.frames, D}), decode_tfm_, normalizer_);
      for (int64_t b = 0; b < B; ++b)
        for (int64_t i = (b * r.frames + prefix_frames) * A; !found[b] && i < (b + 1) * r.frames * A; ++i)
          found[b] = label_on(plan.contacts[i]);
      if (std::all_of(found.begin(), found.end(), [](bool f) { return f; })) break;
    }
    for (int64_t b = 0; b < B; ++b)
      if (!found[b]) seeds[b] = seed_;
    rollout_.sample_seeds = seeds;
    result_.noise_seeds = seeds;
    result_.candidates_tried = tried;
  }

  // A rollout with a sampler (plain DDIM when empty), timed under the phase's name.
  diffusion::Rollout<float> run(Phase phase, const diffusion::SegmentSampler<float>& sampler = {}) {
    const Clock::time_point t0 = Clock::now();
    diffusion::Rollout<float> r =
        diffusion::rollout<float>(model_, schedule_, normalizer_, prefix_, decode_tfm_, rollout_, sampler);
    result_.seconds.emplace_back(phase_name(phase), std::chrono::duration<double>(Clock::now() - t0).count());
    return r;
  }

  // DNO of every segment towards `objective`.
  diffusion::SegmentSampler<float> dno(Phase phase, SegmentObjective<float>& objective,
                                       const DnoOptions& options) {
    return [this, phase, &objective, options](View<float> out, const diffusion::SegmentInput<float>& in) {
      diffusion::DdimChain<float> chain(model_.guided(), in.window, schedule_, options_.activations, model_.arena());
      const int64_t n = in.noise.numel();
      std::vector<float> x(n), d_x(n);
      std::vector<double> terms;
      const Task<float> task = [&](CView<float> z, std::vector<double>& losses, View<float> grad) {
        chain.forward(View<float>(x.data(), in.noise.shape), z);
        objective(CView<float>(x.data(), in.noise.shape), in, losses, terms, View<float>(d_x.data(), in.noise.shape));
        chain.backward(grad, CView<float>(d_x.data(), in.noise.shape));
      };
      DnoOptions o = options;
      o.seed = nn::splitmix64(seed_ ^ nn::splitmix64(phase_key(phase))) + uint64_t(in.segment);
      DnoHooks h;
      h.cancelled = hooks_.cancelled;
      h.progress = [&](const DnoStep& s) {
        report({phase, in.segment, segments(), s.step, s.steps, s.lr, s.task, terms, s.diff, s.decorrelation});
      };
      const DnoResult<float> r = optimize<float>(in.noise, task, o, h);
      chain.forward(out, CView<float>(r.z.data(), in.noise.shape));
    };
  }

  // Classifier guidance: after each denoiser call x0_hat steps down the normalised gradient. Logged:
  // step 0, the loss of plain sampling from the same noise and history (the reference), then the
  // loss of every shifted x0_hat (the last is the sample's).
  diffusion::SegmentSampler<float> guidance(SegmentObjective<float>& objective) {
    return [this, &objective](View<float> out, const diffusion::SegmentInput<float>& in) {
      const int64_t B = in.noise.shape[0], n = in.noise.numel(), per = n / B, T = schedule_.steps();
      std::vector<float> d_x(n);
      std::vector<double> losses, terms;
      const View<float> d_xv(d_x.data(), in.noise.shape);
      diffusion::SampleHooks sh;
      sh.cancelled = hooks_.cancelled;
      const diffusion::Denoise<float> plain = [&](View<float> x0, CView<float> x_t, int64_t t) {
        model_.denoise(x0, x_t, in.window, t);
      };
      diffusion::ddim_sample<float>(out, in.noise, schedule_, plain, sh, in.segment);
      objective(CView<float>(out), in, losses, terms, d_xv);
      report({Phase::Guidance, in.segment, segments(), 0, T, 0.0, losses, terms, {}, {}});
      int64_t step = 0;
      const diffusion::Denoise<float> guided = [&](View<float> x0, CView<float> x_t, int64_t t) {
        model_.denoise(x0, x_t, in.window, t);
        const double step_length = options_.guidance_step / double(options_.guidance_iterations);
        for (int64_t it = 0; it < options_.guidance_iterations; ++it) {
          objective(CView<float>(x0), in, losses, terms, d_xv);
          for (int64_t b = 0; b < B; ++b) {
            const float* g = d_x.data() + b * per;
            double norm = 0;
            for (int64_t i = 0; i < per; ++i) norm += double(g[i]) * g[i];
            norm = std::sqrt(norm);
            if (norm > 0)
              for (int64_t i = 0; i < per; ++i) x0.data[b * per + i] -= float(step_length * g[i] / norm);
          }
        }
        objective(CView<float>(x0), in, losses, terms, d_xv);
        report({Phase::Guidance, in.segment, segments(), ++step, T, 0.0, losses, terms, {}, {}});
      };
      diffusion::ddim_sample<float>(out, in.noise, schedule_, guided, sh, in.segment);
    };
  }

  // Phase 3 on the final rollout, timed and reported as GraspRefine (one segment: the generated frames).
  void refine(diffusion::Rollout<float>& r, const LossWeights& weights,
              const std::vector<losses::GoalPose>& goals, ContactPlan& plan,
              const GraspRefineOptions& options) {
    const Clock::time_point t0 = Clock::now();
    GraspRefineHooks h;
    h.cancelled = hooks_.cancelled;
    h.progress = [&](const DnoStep& s, const std::vector<double>& terms) {
      report({Phase::GraspRefine, 0, 1, s.step, s.steps, s.lr, s.task, terms, s.diff, s.decorrelation});
    };
    refine_grasp(r, prefix_.shape[1], scene_, normalizer_, decode_tfm_, weights, goals, plan, options, h);
    result_.seconds.emplace_back(phase_name(Phase::GraspRefine), std::chrono::duration<double>(Clock::now() - t0).count());
  }

  int64_t segments() const {
    return diffusion::rollout_segments(rollout_.n_frames, model_.context_len(), model_.pred_len());
  }

 private:
  void report(PipelineProgress p) {
    if (hooks_.progress) hooks_.progress(p);
    result_.log.push_back(std::move(p));
  }

  diffusion::CphoiSegmentModel<float>& model_;
  const diffusion::Schedule& schedule_;
  const repr::Normalizer& normalizer_;
  const LossScene& scene_;
  CView<float> prefix_, decode_tfm_;
  uint64_t seed_;
  const PipelineOptions& options_;
  const PipelineHooks& hooks_;
  PipelineResult& result_;
  diffusion::RolloutOptions rollout_;
};

// Body features from `human`, object and contact features from `object` (the same frames).
diffusion::Rollout<float> merge(diffusion::Rollout<float> human, const diffusion::Rollout<float>& object) {
  const int64_t rows = human.batch * human.frames;
  for (int64_t r = 0; r < rows; ++r)
    std::copy_n(object.features.begin() + r * D + repr::kContactPart.begin, D - repr::kContactPart.begin,
                human.features.begin() + r * D + repr::kContactPart.begin);
  return human;
}

// The plan's local points and contact values that differ from `decoded` (the plan as decoded from
// r's features) written into r's generated frames (normalised; the given prefix stays): the output
// shows the contacts phases 2 and 3 were given (the nearest-neighbour baseline's points, the refit
// ones, phase 3's held frames), and the other values keep their bits (no normalisation round trip).
void write_plan_contacts(diffusion::Rollout<float>& r, const ContactPlan& plan, const ContactPlan& decoded,
                         const repr::Normalizer& normalizer, int64_t prefix_frames) {
  const std::vector<float>&mean = normalizer.mean(), &sd = normalizer.stddev();
  const auto write = [&](int64_t row, repr::FeatureRange range, const std::vector<float>& values,
                         const std::vector<float>& before) {
    for (int64_t i = 0; i < range.size; ++i) {
      const int64_t c = range.begin + i, k = row * range.size + i;
      if (values[k] != before[k]) r.features[row * D + c] = (values[k] - mean[c]) / sd[c];
    }
  };
  for (int64_t b = 0; b < r.batch; ++b)
    for (int64_t f = prefix_frames; f < r.frames; ++f) {
      write(b * r.frames + f, repr::kLocalPoints, plan.local_points, decoded.local_points);
      write(b * r.frames + f, repr::kContacts, plan.contacts, decoded.contacts);
    }
}

// The plan's object before phase 2 (object_rest.h): carried to and set down before a release, still
// on the top where a move rests mid-way, at rest where nothing moves it. Returns per sample and
// frame whether its pose changed (empty: nothing ran).
std::vector<uint8_t> edit_plan_object(ContactPlan& plan, const PipelineOptions& o, const LossScene& scene,
                                      int64_t C) {
  std::vector<uint8_t> rested;
  const auto mark = [&](const std::vector<uint8_t>& changed) {
    if (rested.empty()) rested.assign(changed.size(), 0);
    for (size_t i = 0; i < changed.size(); ++i) rested[i] |= changed[i];
  };
  if (o.release_from >= 0) {
    if (o.rests_object()) mark(carry_to_release(plan, C, o.release_from, scene.object_template, scene.table));
    release_hands(plan, o.release_from);
    mark(settle_object(plan, C, o.release_from, scene.object_template, scene.table));
  }
  if (o.rests_object() && o.rest_between[0] >= 0)
    mark(rest_between(plan, C, o.rest_between, scene.object_template, scene.table));
  if (o.rests_object()) mark(rest_object(plan, C, scene.object_template, scene.table));
  return rested;
}

}  // namespace

const char* phase_name(Phase phase) {
  switch (phase) {
    case Phase::Sampling: return "phase0";
    case Phase::ObjectDno: return "phase1";
    case Phase::HumanDno: return "phase2";
    case Phase::SinglePhase: return "single";
    case Phase::Guidance: return "guidance";
    case Phase::GraspRefine: return "phase3";
  }
  HOI_FAIL("DNO: unknown phase");
}

uint64_t candidate_seed(uint64_t seed, int64_t candidate) {
  return candidate == 0 ? seed : nn::splitmix64(seed ^ nn::splitmix64(0x63616e64ull + uint64_t(candidate)));
}

namespace {
// A job's steps by kind: plain sampling, DNO or guidance (cost 1), phase 3.
struct StepCounts {
  int64_t sampling = 0, optimising = 0, refining = 0;
};
StepCounts step_counts(const PipelineOptions& o, int64_t segments, int64_t T) {
  // Classifier guidance logs the unguided reference, then its T guided steps.
  const int64_t per_segment =
      o.mode == Mode::ClassifierGuidance
          ? T + 1
          : (runs_phase1(o.mode) ? o.phase1.steps : 0) + (runs_phase2(o.mode) ? o.phase2.steps : 0);
  return {segments * T, segments * per_segment, o.phase3_steps()};
}
}  // namespace

int64_t pipeline_steps(const PipelineOptions& o, int64_t segments, int64_t denoiser_steps) {
  const StepCounts c = step_counts(o, segments, denoiser_steps);
  return c.sampling + c.optimising + c.refining;
}

double step_cost(Phase phase) {
  switch (phase) {
    case Phase::Sampling:
      return 1.0 / 16;
    case Phase::GraspRefine:
      return 1.0 / 8;
    default:
      return 1;
  }
}

double pipeline_work(const PipelineOptions& o, int64_t segments, int64_t denoiser_steps) {
  const StepCounts c = step_counts(o, segments, denoiser_steps);
  return double(c.sampling) * step_cost(Phase::Sampling) + double(c.optimising) +
         double(c.refining) * step_cost(Phase::GraspRefine);
}

const char* mode_name(Mode mode) {
  for (const ModeName& m : kModeNames)
    if (m.mode == mode) return m.name;
  HOI_FAIL("DNO: unknown mode");
}

bool runs_phase1(Mode m) { return m == Mode::Hoidini || m == Mode::NnContacts || m == Mode::SinglePhase; }
bool runs_phase2(Mode m) { return m == Mode::Hoidini || m == Mode::NnContacts || m == Mode::Phase2Only; }

std::optional<Mode> find_mode(const std::string& name) {
  for (const ModeName& m : kModeNames)
    if (name == m.name) return m.mode;
  return std::nullopt;
}

std::string mode_names() {
  std::string list;
  for (const ModeName& m : kModeNames) list += (list.empty() ? "" : ", ") + std::string(m.name);
  return list;
}

DnoOptions phase1_options(int64_t steps) {
  DnoOptions o;
  o.steps = steps;
  return o;  // the DnoOptions defaults are phase 1's
}

DnoOptions phase2_options(int64_t steps) {
  DnoOptions o;
  o.steps = steps;
  o.perturb_scale = 1e-5;
  o.decorrelate = 10;
  return o;
}

std::vector<losses::GoalPose> job_goals(CView<float> prefix, CView<float> decode_tfm,
                                        const repr::Normalizer& normalizer, int64_t n_frames,
                                        const std::vector<GoalTarget>& requested) {
  const ContactPlan start = plan_from_features(prefix, decode_tfm, normalizer);
  HOI_CHECK(start.frames >= 2, "DNO goals: the prefix needs 2 frames, has ", start.frames);
  const int64_t B = start.batch;
  std::vector<losses::GoalPose> goals = losses::return_to_start_goals<float>(
      CView<float>(start.object_rot.data(), {B, start.frames, 3, 3}),
      CView<float>(start.object_trans.data(), {B, start.frames, 3}), n_frames);
  goals.resize(1);
  for (const GoalTarget& r : requested) {
    HOI_CHECK(r.frame >= 0 && r.frame < n_frames, "goal frame ", r.frame, " is outside [0, ", n_frames, ")");
    losses::GoalPose g;
    g.frames = {r.frame};
    g.location_only = !r.rotation;
    g.weight = kRequestedGoalWeight;
    for (int64_t b = 0; b < B; ++b) {
      g.trans.insert(g.trans.end(), r.translation.begin(), r.translation.end());
      if (r.rotation) g.rot.insert(g.rot.end(), r.rotation->begin(), r.rotation->end());
    }
    goals.push_back(std::move(g));
  }
  return goals;
}

PipelineResult run_pipeline(diffusion::CphoiSegmentModel<float>& model, const diffusion::Schedule& schedule,
                            const repr::Normalizer& normalizer, const LossScene& scene, CView<float> prefix,
                            CView<float> decode_tfm, int64_t n_frames, uint64_t seed,
                            const std::vector<GoalTarget>& goals, const PipelineOptions& options,
                            const PipelineHooks& hooks) {
  options.phase1.validate();
  options.phase2.validate();
  HOI_CHECK(std::isfinite(options.guidance_step) && options.guidance_step >= 0,
            "classifier guidance: the step must be a finite non-negative number");
  HOI_CHECK(options.contact_refit_every >= 0, "DNO: the contact refit interval must be >= 0, got ",
            options.contact_refit_every);
  options.grasp_refine.validate();
  PipelineResult result;
  result.goals = job_goals(prefix, decode_tfm, normalizer, n_frames, goals);
  Pipeline p(model, schedule, normalizer, scene, prefix, decode_tfm, n_frames, seed, options, hooks, result);
  result.noise_seeds.assign(prefix.shape[0], seed);
  result.candidates_tried.assign(prefix.shape[0], 1);
  if (options.candidates() > 1) p.choose_noise(prefix.shape[0], prefix.shape[1]);
  result.phase0 = p.run(Phase::Sampling);
  const std::vector<losses::GoalPose>& g = result.goals;
  const int64_t B = result.phase0.batch;
  const CView<float> tfm = decode_tfm;
  switch (options.mode) {
    case Mode::InferenceOnly:
      result.final = result.phase0;
      return result;
    case Mode::SinglePhase: {
      SegmentObjective<float> both(scene, normalizer, tfm, Objective::Both, options.weights, g, nullptr);
      result.final = p.run(Phase::SinglePhase, p.dno(Phase::SinglePhase, both, options.phase1));
      return result;
    }
    case Mode::ClassifierGuidance: {
      SegmentObjective<float> both(scene, normalizer, tfm, Objective::Both, options.weights, g, nullptr);
      result.final = p.run(Phase::Guidance, p.guidance(both));
      return result;
    }
    case Mode::Hoidini:
    case Mode::Phase2Only:
    case Mode::NnContacts:
      break;
  }
  if (options.mode == Mode::Phase2Only) {
    result.phase1 = result.phase0;
  } else {
    SegmentObjective<float> object(scene, normalizer, tfm, Objective::Object, options.weights, g, nullptr);
    result.phase1 = p.run(Phase::ObjectDno, p.dno(Phase::ObjectDno, object, options.phase1));
  }
  const CView<float> phase1(result.phase1->features.data(), {B, n_frames, D});
  result.plan = plan_from_features(phase1, tfm, normalizer);
  // Phase 1 took the plan's object to the drink's goals: the mouth's place is meaningful only then.
  if (runs_phase1(options.mode) && options.mouth.active()) {
    HOI_CHECK(options.mouth.last < n_frames, "DNO: the mouth goal's frames ", options.mouth.first, "..",
              options.mouth.last, " run past the job's ", n_frames, " frames");
    result.plan->mouth = options.mouth;
  }
  const ContactPlan decoded = *result.plan;  // what the merged result's contact features decode to
  if (options.mode == Mode::NnContacts)
    nearest_neighbour_contacts(*result.plan, phase1, tfm, normalizer, scene);
  // A plan that moves the object with no hand on it gets one, and a second hand where the prompt asks
  // for it (before the release and the rest read its labels).
  if (options.rests_object()) {
    grasp_unheld(*result.plan, prefix.shape[1],
                 plan_from_features(CView<float>(result.phase0.features.data(), {B, n_frames, D}), tfm, normalizer),
                 scene);
    add_second_hand(*result.plan, prefix.shape[1], options.second_hand, scene);
  }
  const std::vector<uint8_t> rested = edit_plan_object(*result.plan, options, scene, prefix.shape[1]);
  SegmentObjective<float> human(scene, normalizer, tfm, Objective::Human, options.weights, g, &*result.plan,
                                options.phase2_refit_every());
  result.final = merge(p.run(Phase::HumanDno, p.dno(Phase::HumanDno, human, options.phase2)), *result.phase1);
  if (options.phase3_steps() > 0)
    p.refine(result.final, options.weights, g, *result.plan, options.grasp_refine);
  write_plan_contacts(result.final, *result.plan, decoded, normalizer, prefix.shape[1]);
  if (!rested.empty()) write_plan_object(result.final, *result.plan, rested, normalizer, prefix.shape[1]);
  return result;
}

}  // namespace hoidini::dno
