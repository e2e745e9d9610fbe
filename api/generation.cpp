#include "generation.h"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "eval/sample_metrics.h"
#include "hash.h"
#include "geometry/sampling.h"
#include "nn/rng.h"
#include "repr/features.h"

namespace hoidini::api {

namespace {

namespace fs = std::filesystem;
// Keys of the seeded streams derived from a job's seed.
constexpr uint64_t kCloudKey = 0x636c6f7564ull, kGraphKey = 0x6670735f7374ull;

}  // namespace

std::unique_ptr<GenerationModel> load_generation_model(const std::string& path) {
  HOI_CHECK(fs::is_regular_file(path), "no model file at ", path, " (name one, or set $HOIDINI_MODEL)");
  nn::ModelFile file = nn::read_model(path);
  repr::Normalizer normalizer = repr::Normalizer::read(file.file);
  auto m = std::unique_ptr<GenerationModel>(new GenerationModel{path, fs::file_size(path), fnv1a64_file(path),
                                                                std::move(file), std::move(normalizer), nullptr});
  const nn::CphoiConfig& cfg = m->config();
  HOI_CHECK(cfg.n_feats == repr::kFeatureDim, path, ": the model has ", cfg.n_feats, " features per frame, the representation ",
            repr::kFeatureDim);
  HOI_CHECK(m->embedded(), path,
            ": the model takes external text features (DistilBERT), which generate does not provide yet");
  m->net = std::make_unique<nn::Cphoi<float>>(cfg, m->file.params);
  return m;
}

JobCondition::JobCondition(const GenerationModel& model, const std::string& prompt, const geometry::Mesh& mesh,
                           int64_t samples, uint64_t seed, double guidance)
    : samples_(samples) {
  const nn::CphoiConfig& cfg = model.config();
  const int64_t K = samples, N = cfg.n_points;
  geometry::Mesh centred = mesh;
  geometry::centre_at_vertex_mean(centred);
  for (int64_t k = 0; k < K; ++k) {
    nn::Rng rng(nn::splitmix64(seed ^ kCloudKey) + static_cast<uint64_t>(k));
    const geometry::SurfaceSamples cloud = geometry::sample_surface(centred, N, rng);
    points_.insert(points_.end(), cloud.points.begin(), cloud.points.end());
    normals_.insert(normals_.end(), cloud.normals.begin(), cloud.normals.end());
  }
  const nn::CView<float> pos(points_.data(), {K, N, 3});
  graph_ = nn::build_pointnet_graph<float>(pos, cfg.pointnet, nn::splitmix64(seed ^ kGraphKey));
  // A placeholder root transform: the rollout sets the real one before every segment.
  tfm_.assign(K * 16, 0.f);
  for (int64_t k = 0; k < K; ++k)
    for (int i = 0; i < 4; ++i) tfm_[k * 16 + 5 * i] = 1.f;
  const nn::Cphoi<float>& net = *model.net;
  nn::CphoiCondition<float> cond{nn::CView<float>(tfm_.data(), {K, 4, 4}), pos,
                                 nn::CView<float>(normals_.data(), {K, N, 3}), &graph_, {}};
  cond.text = net.text_encoder()->encode(std::vector<std::string>(K, prompt), nn::RunMode{}, job_arena_, false);
  const bool guided = guidance != 1.0;
  net.encode_condition(mem_, cond, guided ? nn::MemoryRows::guided(K) : nn::MemoryRows::plain(K), nn::RunMode{},
                       job_arena_, false);
  segment_model_ = std::make_unique<diffusion::CphoiSegmentModel<float>>(net, mem_, guidance, call_arena_);
}

uint64_t loss_points_seed(uint64_t job_seed) { return nn::splitmix64(job_seed ^ 0x6c6f7373ull); }

dno::PipelineOptions pipeline_options(const GenerationModel& model, dno::Mode mode,
                                      const DnoRequest& request) {
  const bool embedded = model.embedded();
  const int64_t n = embedded ? dno::kEmbeddedDnoSteps : dno::kPaperDnoSteps;
  const std::array<int64_t, 2> s = request.steps.value_or(std::array{n, n});
  const std::array<double, 2> r =
      request.lr.value_or(embedded ? dno::kEmbeddedDnoLr : std::array{dno::kPaperDnoLr, dno::kPaperDnoLr});
  dno::PipelineOptions o;
  o.mode = mode;
  o.phase1 = dno::phase1_options(s[0]);
  o.phase2 = dno::phase2_options(s[1]);
  o.phase1.lr = r[0];
  o.phase2.lr = r[1];
  if (embedded) o.weights.penetration = dno::kEmbeddedPenetrationWeight;
  o.contact_refit_every = request.contact_refit.value_or(embedded ? dno::kEmbeddedContactRefitEvery : 0);
  o.grasp_refine.steps = request.grasp_refine.value_or(embedded ? dno::kEmbeddedGraspRefineSteps : 0);
  o.contact_candidates = request.contact_candidates.value_or(embedded ? dno::kEmbeddedContactCandidates : 1);
  o.object_rest = request.object_rest.value_or(embedded);
  o.guidance_step = request.cg_scale;
  return o;
}

eval::SampleEvaluation output_evaluation(const MetricScene& scene, const diffusion::Rollout<float>& out, int64_t k,
                                         nn::CView<float> decode_tfm, const dno::ContactPlan* plan,
                                         const std::vector<losses::GoalPose>& goals, bool requested,
                                         int64_t context_len, const eval::PromptLabels* labels) {
  const int64_t F = out.frames, D = repr::kFeatureDim, A = body::kAnchors;
  eval::SampleMetricsInput in;
  in.body = scene.body;
  in.object = scene.object;
  in.contact_vertices = scene.losses->contact_view();
  in.table = &scene.losses->table;
  in.normalizer = scene.normalizer;
  in.features = {out.features.data() + k * F * D, {F, D}};
  in.decode_tfm = decode_tfm;
  if (plan) {
    const int64_t PF = plan->frames;
    HOI_CHECK(PF == F, "metrics: the plan has ", PF, " frames, the output ", F);
    in.target_contacts = {plan->contacts.data() + k * F * A, {F, A}};
    in.target_local_points = {plan->local_points.data() + k * F * A * 3, {F, A, 3}};
    in.target_rot = {plan->object_rot.data() + k * F * 9, {F, 3, 3}};
    in.target_trans = {plan->object_trans.data() + k * F * 3, {F, 3}};
  }
  // Sample k's goals on the generated frames; the first (the start pose held before the reach) only
  // without requested goals.
  for (size_t i = requested ? 1 : 0; i < goals.size(); ++i) {
    const losses::GoalPose& g = goals[i];
    losses::GoalPose s;
    for (int64_t f : g.frames)
      if (f >= context_len) s.frames.push_back(f);
    s.location_only = g.location_only;
    s.trans.assign(g.trans.begin() + 3 * k, g.trans.begin() + 3 * k + 3);
    if (!g.location_only) s.rot.assign(g.rot.begin() + 9 * k, g.rot.begin() + 9 * k + 9);
    if (!s.frames.empty()) in.goals.push_back(std::move(s));
  }
  in.fps = scene.losses->fps;
  in.classifier = scene.classifier;
  return eval::evaluate_sample(in, labels);
}

nlohmann::json metrics_json(const eval::Metrics& m) {
  return {{"penetration_mm", m.penetration_mm},
          {"penetration_frames", m.penetration_frames},
          {"floating_mm", m.floating_mm},
          {"floating_frames", m.floating_frames},
          {"contact_distance_mm", m.contact_distance_mm},
          {"active_anchors", m.active_anchors},
          {"anchor_surface_mm", m.anchor_surface_mm},
          {"goal_error_cm", m.goal_error_cm},
          {"goal_frames", m.goal_frames},
          {"foot_skate_cm", m.foot_skate_cm},
          {"jitter", m.jitter}};
}

nlohmann::json evaluation_json(const eval::SampleEvaluation& e) {
  using nlohmann::json;
  json j = metrics_json(e.metrics);
  if (!e.interaction.passed)  // no interaction: nothing to measure a contact by, not a perfect one
    for (const char* k : {"penetration_mm", "floating_mm", "contact_distance_mm", "anchor_surface_mm"}) j[k] = nullptr;
  j["interaction"] = e.interaction.passed;
  j["object_travel_m"] = e.interaction.value;
  const eval::Plausibility& p = e.plausibility;
  j["plausibility"] = {
      {"passed", p.passed()},
      {"max_foot_glide_cm", p.max_foot_glide_cm},
      {"steps", p.steps},
      {"table_depth_cm", p.table_depth_cm},
      {"first_contact_frame", p.first_contact},
      {"last_contact_frame", p.last_contact},
      {"pre_contact_motion_mm", p.pre_contact_motion_mm},
      {"pre_contact_sink_mm", p.pre_contact_sink_mm},
      {"post_release_motion_mm", p.post_release_motion_mm},
      {"post_release_sink_mm", p.post_release_sink_mm},
      {"object_in_body_mm", p.object_in_body_mm ? json(*p.object_in_body_mm) : json(nullptr)},
      {"knee_deg", p.knee_deg},
      {"elbow_deg", p.elbow_deg},
      {"hip_deg", p.hip_deg},
      {"spine_deg", p.spine_deg},
      {"lean_deg", p.lean_deg}};
  if (e.prompt) {
    json checks = json::array();
    for (const eval::CheckResult& c : e.prompt->checks)
      checks.push_back({{"name", c.name}, {"passed", c.passed}, {"value", c.value}});
    j["prompt_checks"] = {{"passed", e.prompt->passed()}, {"checks", checks}};
  }
  if (e.recognition) {
    const eval::ActionRecognition& r = *e.recognition;
    json probs = json::object();
    for (size_t k = 0; k < r.classes.size(); ++k) probs[r.classes[k]] = r.probabilities[k];
    j["recognition"] = {{"classifier", r.classifier},
                        {"action", r.name()},
                        {"confidence", r.probabilities[r.action]},
                        {"probabilities", probs},
                        {"embedding", r.embedding}};
  }
  return j;
}

}  // namespace hoidini::api
