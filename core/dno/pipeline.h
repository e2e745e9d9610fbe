// The two-phase generation of spec 10 and the paper's baselines, over the autoregressive rollout:
//
//   phase 0  plain DDIM sampling from the seeded noise (the "inference only" output);
//   phase 1  DNO per segment with the object-centric losses (Objective::Object);
//   plan     phase 1's contact pairs and object trajectory, fixed (objective.h ContactPlan);
//   phase 2  DNO per segment with the human-centric losses towards the plan, restarted from the
//            same seeded noise (spec 10.2);
//   merge    body features from phase 2, object and contact features from phase 1;
//   phase 3  (ours, optional) the grasp refinement of the arms and fingers (grasp_refine.h).
//
// Modes (docs/dno.md): hoidini (the above), inference_only (phase 0), phase2_only (phase 1 is phase
// 0), single_phase (one DNO pass, both loss lists, own targets), nn_contacts (the plan's local
// points replaced by the nearest template vertices to phase 1's anchors, spec 16.3 fixed) and
// classifier_guidance (at each of the model's own T DDIM steps x0_hat steps down the normalised
// gradient of both loss lists; spec 16.4's 500-step schedule is not used).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "diffusion/chain_grad.h"
#include "diffusion/sampler.h"
#include "dno/grasp_refine.h"
#include "dno/object_rest.h"
#include "dno/objective.h"
#include "dno/optimizer.h"
#include "dno/second_hand.h"

namespace hoidini::dno {

enum class Mode { Hoidini, InferenceOnly, Phase2Only, SinglePhase, NnContacts, ClassifierGuidance };
inline constexpr std::array<Mode, 6> kModes = {Mode::Hoidini,     Mode::InferenceOnly, Mode::Phase2Only,
                                               Mode::SinglePhase, Mode::NnContacts,    Mode::ClassifierGuidance};
const char* mode_name(Mode mode);
// Whether a mode runs the object-centric DNO (phase 1, or single_phase's one pass with phase 1's
// options) and the human-centric DNO (phase 2).
bool runs_phase1(Mode mode);
bool runs_phase2(Mode mode);
// The mode of a name (mode_name's), nullopt for another; mode_names() lists them ("hoidini, ...").
std::optional<Mode> find_mode(const std::string& name);
std::string mode_names();

// Spec 9.3: phase 1 (perturbation 1e-6, decorrelation 1000) and phase 2 (1e-5, 10).
DnoOptions phase1_options(int64_t steps);
DnoOptions phase2_options(int64_t steps);
// DNO steps per phase: the paper profile's 350; the embedded profile's, chosen for the 5-minute budget
// of one default job on 2 cores (docs/dno.md).
inline constexpr int64_t kPaperDnoSteps = 350, kEmbeddedDnoSteps = 200;
// Peak learning rates: the paper's 0.9; the embedded model's phase 1 at 0.9 tends to leave the object
// on the table (no contact, no static loss), 0.3 keeps the interaction (docs/dno.md).
inline constexpr double kPaperDnoLr = 0.9;
inline constexpr std::array<double, 2> kEmbeddedDnoLr = {0.3, 0.3};
// The embedded profile's penetration weight (the paper's is LossWeights' 0.05): at 0.05 the mug drink
// kept the mug's wall 5 mm inside the fingers in every lifted frame; 0.5 halves the depth and trades
// some contact distance for it (measured, docs/dno.md).
inline constexpr double kEmbeddedPenetrationWeight = 0.5;
// The embedded profile refits its blurred contact points to the hand's shape every 50 phase-2 steps
// (PipelineOptions::contact_refit_every; docs/dno.md); the paper profile keeps the fixed points.
inline constexpr int64_t kEmbeddedContactRefitEvery = 50;
// The embedded profile's phase-3 steps (grasp_refine.h; about 22 s for the default job on 2 cores;
// why 900, docs/decisions.md "Grasp refinement"); the paper profile runs no phase 3.
inline constexpr int64_t kEmbeddedGraspRefineSteps = 900;
// The embedded profile draws up to this many noise candidates per sample by plain sampling and keeps
// the first whose sample plans a contact (PipelineOptions::contact_candidates; docs/dno.md); the
// paper profile samples once, as the reference does.
inline constexpr int64_t kEmbeddedContactCandidates = 8;

// A requested object pose at one absolute frame (the mesh frame's), for every sample.
struct GoalTarget {
  int64_t frame = 0;
  std::array<double, 3> translation{};
  std::optional<std::array<double, 9>> rotation;  // column convention; unset: location only
};

// A requested goal's weight relative to LossWeights::goal: on the embedded model a single-frame
// request ended 17 cm off at 1, 0.2-1.7 cm off at 10 and under 1 mm at 30 (measured, docs/dno.md).
inline constexpr double kRequestedGoalWeight = 30;

// The goals of a job (spec 11.1): the object's own frame-1 pose over frames [0, 28) (it stays where
// it is until the reach), then the requested poses (weight kRequestedGoalWeight). The reference also
// asks for the frame-1 pose over the last 22 frames (put back); we do not by default: in a short job
// (115 frames) the optimiser then meets it by never lifting the object (measured, docs/dno.md). A
// request can ask for it. prefix [B, C, 721] normalised, decode_tfm [B, 4, 4].
std::vector<losses::GoalPose> job_goals(CView<float> prefix, CView<float> decode_tfm,
                                        const repr::Normalizer& normalizer, int64_t n_frames,
                                        const std::vector<GoalTarget>& requested);

struct PipelineOptions {
  Mode mode = Mode::Hoidini;
  DnoOptions phase1 = phase1_options(kPaperDnoSteps), phase2 = phase2_options(kPaperDnoSteps);
  LossWeights weights;
  // Phase 2 re-derives the plan's active contact points from the hand's shape every this many steps
  // of a segment (contact_refit.h; 0: the reference's fixed points). Not in nn_contacts, whose points
  // define the baseline.
  int64_t contact_refit_every = 0;
  // The interval phase 2 runs with: contact_refit_every, 0 in nn_contacts.
  int64_t phase2_refit_every() const { return mode == Mode::NnContacts ? 0 : contact_refit_every; }
  // Phase 3 after the merge (steps 0: none). Like the refit, not in nn_contacts, whose points define
  // the baseline.
  GraspRefineOptions grasp_refine;
  // Noise candidates per sample (hoidini and phase2_only; 1: the seed's noise alone). Before the
  // phases, candidate c's noise (c = 0 is the seed's) is sampled plainly, and a sample keeps the
  // first candidate whose generated frames have a contact label on; with none, candidate 0.
  int64_t contact_candidates = 1;
  // The object rests until the hand moves it and after it is released, and the hand carries it to
  // a release (object_rest.h; hoidini and phase2_only): the plan's poses there, and so the result's.
  bool object_rest = false;
  // From this output frame on the plan releases the object (release_hands: no contact labels, the
  // hands kept clear of it in phases 2 and 3); -1: never. Set by the job layer for prompts that leave
  // the object resting at the end (api/prompt_goals.h); hoidini, phase2_only and nn_contacts.
  int64_t release_from = -1;
  // Output frames [rest_between[0], rest_between[1]) in which the plan's object lies still on the top
  // mid-way, a hand on it (object_rest.h rest_between; with object_rest): set by the job layer for a
  // move that then goes back (api/prompt_goals.h); {-1, -1}: none.
  std::array<int64_t, 2> rest_between{-1, -1};
  // Both hands, or a hand-over, for prompts that ask for them (second_hand.h; hoidini and
  // phase2_only, with object_rest). Set by the job layer.
  SecondHand second_hand;
  // Where the prompt drinks, phase 2 holds the mouth where the drink's goals put it (objective.h
  // MouthGoal, losses/mouth.h; modes that run phase 1). Set by the job layer.
  MouthGoal mouth;
  bool rests_object() const { return object_rest && (mode == Mode::Hoidini || mode == Mode::Phase2Only); }
  int64_t candidates() const {
    return mode == Mode::Hoidini || mode == Mode::Phase2Only ? std::max<int64_t>(1, contact_candidates) : 1;
  }
  // The steps phase 3 runs: grasp_refine.steps in hoidini and phase2_only, else 0.
  int64_t phase3_steps() const {
    return runs_phase2(mode) && mode != Mode::NnContacts ? grasp_refine.steps : 0;
  }
  // Classifier guidance: per sampling step x0_hat takes `guidance_iterations` normalised gradient
  // steps of guidance_step / guidance_iterations each (feature units of the normalised space).
  double guidance_step = 2.0;
  int64_t guidance_iterations = 8;
  diffusion::ChainActivations activations = diffusion::ChainActivations::Store;
};

// The stages a job reports its steps in: plain sampling's denoiser steps (phase 0), the DNO phases,
// single_phase's one DNO pass, classifier guidance's sampling steps and phase 3's grasp refinement.
enum class Phase { Sampling, ObjectDno, HumanDno, SinglePhase, Guidance, GraspRefine };
// "phase0", "phase1", "phase2", "single", "guidance", "phase3": the names of losses.csv, the
// timings and the DNO streams' keys.
const char* phase_name(Phase phase);

// One step of one segment (a denoiser step of plain sampling, a DNO or guidance step), for every sample.
struct PipelineProgress {
  Phase phase = Phase::Sampling;
  int64_t segment = 0, segments = 0, step = 0, steps = 0;
  double lr = 0;                // 0 for plain sampling and guidance
  std::vector<double> loss;     // [B] weighted task loss (empty for plain sampling)
  std::vector<double> terms;    // [B * kTerms] unweighted
  std::vector<double> diff, decorrelation;  // [B] (DNO only)
};

// The steps a job of `segments` segments reports through PipelineHooks::progress: per segment the
// model's `denoiser_steps` of plain sampling, then its DNO or guidance steps; then phase 3's.
int64_t pipeline_steps(const PipelineOptions& options, int64_t segments, int64_t denoiser_steps);
// A step's cost relative to a DNO step (1): a plain DDIM step (one guided denoiser call, no
// backward) about 1/16, a phase-3 step (the losses alone, no denoiser) about 1/8; measured on the
// default job on 2 cores (docs/decisions.md "Progress weighs the steps"). For the share of a job done
// and its estimates: with 900 phase-3 steps, step counts alone put 69 % of the default job in the
// 22 % of its time that phase 3 takes.
double step_cost(Phase phase);
// pipeline_steps' steps, each weighted by step_cost.
double pipeline_work(const PipelineOptions& options, int64_t segments, int64_t denoiser_steps);

struct PipelineHooks {
  std::function<void(const PipelineProgress&)> progress;  // after every step pipeline_steps counts
  std::function<bool()> cancelled;  // checked before every denoiser call and DNO step
};

// The noise seed of candidate c of a job's seed: the seed itself for c = 0.
uint64_t candidate_seed(uint64_t seed, int64_t candidate);

struct PipelineResult {
  std::vector<uint64_t> noise_seeds;      // per sample: the candidate's seed its noise comes from
  std::vector<int64_t> candidates_tried;  // per sample
  diffusion::Rollout<float> final;
  diffusion::Rollout<float> phase0;
  std::optional<diffusion::Rollout<float>> phase1;  // modes with a plan
  std::optional<ContactPlan> plan;  // what phases 2 and 3 realised, refits included (modes with a plan)
  std::vector<losses::GoalPose> goals;
  std::vector<PipelineProgress> log;  // every DNO, guidance and phase-3 step, in order
  std::vector<std::pair<std::string, double>> seconds;  // per phase
};

// model's memory holds the job's condition (text, object); prefix [B, C, 721] and decode_tfm
// [B, 4, 4] as diffusion::rollout takes them. Same inputs, options and threads: identical results.
PipelineResult run_pipeline(diffusion::CphoiSegmentModel<float>& model, const diffusion::Schedule& schedule,
                            const repr::Normalizer& normalizer, const LossScene& scene, CView<float> prefix,
                            CView<float> decode_tfm, int64_t n_frames, uint64_t seed,
                            const std::vector<GoalTarget>& goals, const PipelineOptions& options,
                            const PipelineHooks& hooks = {});

}  // namespace hoidini::dno
