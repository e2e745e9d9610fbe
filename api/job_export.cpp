#include "job_export.h"

#include "glb_writer.h"
#include "animation_json.h"
#include "hash.h"
#include "repr/features.h"
#include "repr/world_motion.h"

#include <filesystem>

namespace hoidini::api {

namespace {

using nlohmann::json;
constexpr float kContactOn = 0.5f;  // a decoded contact value above this is a contact

json dno_options_json(const dno::DnoOptions& o) {
  return {{"steps", o.steps},
          {"lr", o.lr},
          {"warmup", o.warmup},
          {"perturb_scale", o.perturb_scale},
          {"diff_penalty", o.diff_penalty},
          {"decorrelate", o.decorrelate}};
}

json dno_json(dno::Mode mode, const dno::PipelineOptions& o, int64_t segments) {
  json j = {{"mode", dno::mode_name(mode)}, {"segments", segments}};
  if (dno::runs_phase1(mode)) j["phase1"] = dno_options_json(o.phase1);
  if (dno::runs_phase2(mode)) {
    j["phase2"] = dno_options_json(o.phase2);
    j["phase2"]["contact_refit_every"] = o.phase2_refit_every();
  }
  if (o.phase3_steps() > 0) {
    const dno::GraspRefineOptions& g = o.grasp_refine;
    j["phase3"] = {{"steps", o.phase3_steps()},
                   {"lr", g.lr},
                   {"warmup", g.warmup},
                   {"penetration_weight", g.penetration_weight},
                   {"refit_every", g.refit_every}};
  }
  if (mode == dno::Mode::ClassifierGuidance) j["cg_scale"] = o.guidance_step;
  if (o.candidates() > 1) j["contact_candidates"] = o.candidates();
  if (o.rests_object()) j["object_rest"] = true;
  if (o.release_from >= 0 && runs_phase2(mode)) j["release_from"] = o.release_from;
  if (o.rests_object() && o.rest_between[0] >= 0) j["rest_between"] = o.rest_between;
  if (o.mouth.active() && runs_phase2(mode)) j["mouth_frames"] = {o.mouth.first, o.mouth.last};
  if (o.rests_object() && o.second_hand.hands == dno::Hands::Both) j["second_hand"] = "both";
  if (o.rests_object() && o.second_hand.hands == dno::Hands::Pass) j["pass_at"] = o.second_hand.pass_at;
  if (o.rests_object() && o.second_hand.hands == dno::Hands::Named)
    j["second_hand"] = o.second_hand.named == 0 ? "left" : "right";
  if (mode != dno::Mode::InferenceOnly) {
    const std::array<double, dno::kTerms> w = o.weights.by_term();
    json weights = json::object();
    for (int t = 0; t < dno::kTerms; ++t) weights[dno::term_name(t)] = w[t];
    j["weights"] = weights;
  }
  return j;
}

Animation decode_sample(const ExportContext& c, const float* features, int64_t F) {
  const PreparedJob& job = *c.job;
  repr::WorldMotion w =
      repr::world_motion(nn::CView<float>(features, {F, repr::kFeatureDim}),
                         nn::CView<float>(job.start.decode_tfm.data(), {4, 4}), c.model->normalizer, *c.body);
  Animation a;
  a.frames = F;
  a.object_name = job.object_name;
  a.object_units = job.object_units;
  a.object_scale = job.object_scale;
  a.root_translation = std::move(w.trans);
  a.local_rotations = std::move(w.local_rot);
  a.joint_positions = std::move(w.joints);  // the exported skeleton's: forward kinematics of the rotations
  a.object_translation = std::move(w.object_trans);
  a.object_rotation = std::move(w.object_rot);
  a.contact_points = std::move(w.local_points);
  a.anchor_vertices.assign(c.body->anchors.begin(), c.body->anchors.end());
  a.contact.resize(w.contacts.size());
  for (size_t i = 0; i < w.contacts.size(); ++i) a.contact[i] = w.contacts[i] > kContactOn;
  a.validate();
  return a;
}

}  // namespace

json job_provenance(const GenerationRequest& req, const PreparedJob& job, const GenerationModel& model) {
  const nn::CphoiConfig& cfg = model.config();
  json scene = resolved_scene_json(job.scene);
  if (req.start.sequence)
    scene["start"] = {{"sequence", req.start.sequence->id}, {"first_frame", req.start.first_frame}};
  return {{"version", HOIDINI_VERSION},
          {"model",
           {{"file", std::filesystem::path(model.path).filename().string()},
            {"bytes", model.bytes},
            {"fnv1a64", hex64(model.fnv1a64)}}},
          {"seed", job.seed},
          {"threads", job.threads},
          {"request", req.to_json()},
          {"scene", scene},
          {"sampler",
           {{"method", "ddim"},
            {"eta", 0},
            {"steps", cfg.diffusion_steps},
            {"guidance", req.guidance},
            {"segments", job.segments},
            {"context_len", cfg.context_len},
            {"pred_len", cfg.pred_len}}},
          {"dno", dno_json(req.mode, job.options, job.segments)},
          {"goals_applied", req.mode != dno::Mode::InferenceOnly},
          {"prompt_reading",
           {{"text", job.prompt.text},
            {"replaced", job.prompt.replaced},
            {"dropped", job.prompt.dropped},
            {"unknown", job.prompt.unknown},
            {"understood",
             {{"action", job.prompt.action},
              {"actions", job.prompt.actions},
              {"object", job.prompt.object},
              {"hand", job.prompt.hand},
              {"end", job.prompt.end},
              {"relocate", job.prompt.relocate},
              {"direction", job.prompt.direction},
              {"distance_m", job.prompt.distance_m > 0 ? nlohmann::json(job.prompt.distance_m) : nlohmann::json(nullptr)},
              {"degree", job.prompt.degree}}}}},
          {"goals_from_prompt", job.goals_from_prompt},
          {"warnings", job.warnings}};
}

SampleOutput export_output(const ExportContext& c, const diffusion::Rollout<float>& r, int64_t k, const std::string& name,
                           const dno::ContactPlan* plan) {
  const PreparedJob& job = *c.job;
  const int64_t F = r.frames, D = repr::kFeatureDim, S = job.segments;
  SampleOutput out;
  out.name = name;
  out.sample = k;
  out.animation = decode_sample(c, r.features.data() + k * F * D, F);
  out.quality = output_evaluation(*c.metrics, r, k, nn::CView<float>(job.start.decode_tfm.data(), {4, 4}), plan,
                                  *c.goals, c.goals_requested, c.model->config().context_len, c.labels);
  json prov = *c.provenance;
  prov["sample"] = k;
  json tfms = json::array();
  for (int64_t s = 0; s < S; ++s)
    tfms.push_back(std::vector<float>(r.root_tfms.begin() + (k * S + s) * 16, r.root_tfms.begin() + (k * S + s + 1) * 16));
  prov["root_transforms"] = tfms;
  if (c.noise_seeds) prov["noise"] = {{"seed", (*c.noise_seeds)[k]}, {"candidates_tried", (*c.candidates_tried)[k]}};
  out.json = animation_to_json(out.animation, "builtin", evaluation_json(out.quality), prov);
  const std::vector<uint8_t> glb =
      encode_glb(*c.body, out.animation, job.mesh, {StaticMesh{"table", job.scene.table.mesh()}}, job.look);
  out.glb.assign(glb.begin(), glb.end());
  return out;
}

}  // namespace hoidini::api
