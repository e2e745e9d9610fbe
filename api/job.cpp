#include "job.h"

#include <omp.h>

#include <random>

#include "nn/check.h"
#include "prompt_goals.h"
#include "quaternion.h"

namespace hoidini::api {

namespace {

using detail::concat;

// The checks that need the model and the library (validate() has run).
void check_against_model(const GenerationRequest& r, const GenerationModel& model, const ObjectLibrary& objects,
                         std::vector<FieldViolation>& out) {
  const int64_t C = model.config().context_len;
  if (r.frames <= C)
    out.push_back({"frames", concat("leaves no frame to generate after the model's ", C, "-frame start (use at least ",
                                    C + 1, "), got ", r.frames)});
  for (size_t i = 0; i < r.goals.size(); ++i)
    if (r.goals[i].frame < C)
      out.push_back({index_path("goals", i) + ".frame",
                     concat("lies in the model's ", C, "-frame start, which is given, not generated (use a frame of at least ",
                            C, "), got ", r.goals[i].frame)});
  if (!r.object.library.empty() && !objects.find(r.object.library))
    out.push_back({"object.library", "is not a library object ('" + r.object.library + "'; available: " + objects.names() + ")"});
  if (r.start.sequence && r.start.first_frame + C > r.start.sequence->frames())
    out.push_back({"start.firstFrame", concat("leaves fewer than the model's ", C, " start frames of sequence ",
                                              r.start.sequence->id, " (", r.start.sequence->frames(), " frames)")});
}

// What the mode will not use of the request, for people.
std::vector<std::string> ignored_options(const GenerationRequest& r) {
  std::vector<std::string> w;
  const char* mode = dno::mode_name(r.mode);
  const bool dno = dno::runs_phase1(r.mode) || dno::runs_phase2(r.mode);
  const bool phase3 = dno::runs_phase2(r.mode) && r.mode != dno::Mode::NnContacts;
  if (r.dno.steps && !dno) w.push_back(concat("dno.steps has no effect in mode ", mode));
  if (r.dno.lr && !dno) w.push_back(concat("dno.lr has no effect in mode ", mode));
  if (r.dno.contact_refit && !phase3) w.push_back(concat("dno.contactRefit has no effect in mode ", mode));
  if (r.dno.grasp_refine && !phase3) w.push_back(concat("dno.graspRefine has no effect in mode ", mode));
  const bool candidates = r.mode == dno::Mode::Hoidini || r.mode == dno::Mode::Phase2Only;
  if (r.dno.contact_candidates && !candidates) w.push_back(concat("dno.contactCandidates has no effect in mode ", mode));
  if (r.dno.object_rest && !candidates) w.push_back(concat("dno.objectRest has no effect in mode ", mode));
  if (!r.goals.empty() && r.mode == dno::Mode::InferenceOnly)
    w.push_back(concat("goals are not applied in mode ", mode));
  return w;
}

// The object's mesh and how the outputs name it.
void resolve_object(const GenerationRequest& r, const ObjectLibrary& objects, PreparedJob& job) {
  if (r.object.mesh) {
    const MeshObject& m = *r.object.mesh;
    job.mesh = &m.loaded.mesh;
    if (!m.loaded.appearance.empty()) job.look = &m.loaded.appearance;
    for (const std::string& note : m.loaded.appearance_notes) job.warnings.push_back(concat("object ", m.name, ": ", note));
    job.object_name = m.name;
    job.object_units = geometry::units_name(m.loaded.units);
    job.object_scale = m.loaded.scale;
    if (!m.loaded.units_note.empty())
      job.warnings.push_back(concat("object ", m.name, ": ", m.loaded.units_note, " (scale ", m.loaded.scale,
                                    "); the outputs are in metres"));
  } else {
    job.mesh = &objects.mesh(r.object.library);
    job.object_name = r.object.library;
  }
}

// The start (canonical in the request's scene, or a sequence's frames in its own scene), replicated
// per sample. Throws JobError for a scene the mesh cannot be placed in.
void resolve_start(const GenerationRequest& r, const GenerationModel& model, const body::BodyModel& body,
                   PreparedJob& job) {
  const int64_t C = model.config().context_len, K = r.samples, D = repr::kFeatureDim;
  if (r.start.sequence) {
    const data::Sequence& seq = *r.start.sequence;
    std::array<geometry::Vec3d, 4> corners;
    for (int c = 0; c < 4; ++c) corners[c] = {seq.table[3 * c], seq.table[3 * c + 1], seq.table[3 * c + 2]};
    job.scene.table = geometry::Table(corners);
    body::ObjectPose pose;
    const int64_t f = r.start.first_frame;
    std::copy_n(seq.object_rot.begin() + f * 9, 9, pose.rotation.begin());
    std::copy_n(seq.object_trans.begin() + f * 3, 3, pose.translation.begin());
    job.scene.object = pose;
    job.start = diffusion::start_from_sequence(seq, f, C, model.normalizer);
  } else {
    std::vector<FieldViolation> violations;
    std::optional<diffusion::SceneSpec> scene =
        resolve_scene(r.scene, *job.mesh, r.table_height, "scene", KeyStyle::Camel, violations);
    if (!scene) throw JobError(std::move(violations));
    job.scene = *scene;
    job.start = diffusion::canonical_start(body, *job.mesh, job.scene, model.normalizer, C);
  }
  job.prefix.resize(K * C * D);
  job.decode_tfm.resize(K * 16);
  for (int64_t k = 0; k < K; ++k) {
    std::copy(job.start.features.begin(), job.start.features.end(), job.prefix.begin() + k * C * D);
    std::copy(job.start.decode_tfm.begin(), job.start.decode_tfm.end(), job.decode_tfm.begin() + k * 16);
  }
}

// What the prompt asks, as goals (prompt_goals.h), unless the request names goals of its own, starts
// from a sequence or only samples.
void add_prompt_goals(const GenerationRequest& r, const body::BodyModel& body, PreparedJob& job) {
  if (!r.goals.empty() || r.start.sequence || r.mode == dno::Mode::InferenceOnly) return;
  PromptGoals p = prompt_goals(job.prompt, job.scene, *job.mesh, body, r.frames);
  job.goals_from_prompt = int64_t(p.goals.size());
  job.goals.insert(job.goals.end(), p.goals.begin(), p.goals.end());
  job.warnings.insert(job.warnings.end(), p.said.begin(), p.said.end());
  job.options.release_from = p.release_from;
  job.options.rest_between = p.rest_between;
  job.options.second_hand = p.second_hand;
  job.options.mouth = p.mouth;
}

}  // namespace

PreparedJob prepare_job(const GenerationRequest& r, const GenerationModel& model, const body::BodyModel& body,
                        const ObjectLibrary& objects, const RequestLimits& limits) {
  std::vector<FieldViolation> violations = r.validate(limits);
  std::vector<FieldViolation> more;
  check_against_model(r, model, objects, more);
  for (FieldViolation& v : more) {  // a field validate() found wrong is not named twice
    bool named = false;
    for (const FieldViolation& w : violations) named = named || w.field == v.field;
    if (!named) violations.push_back(std::move(v));
  }
  if (!violations.empty()) throw JobError(std::move(violations));
  PreparedJob job;
  job.seed = r.seed ? *r.seed : (uint64_t{std::random_device{}()} << 32) ^ std::random_device{}();
  job.threads = r.threads > 0 ? r.threads : omp_get_max_threads();
  job.warnings = ignored_options(r);
  job.prompt = nn::read_prompt(r.prompt, nn::WordTokenizer(model.config().compact_text.vocab));
  if (job.prompt.changed()) {
    std::string how;
    for (const auto& [from, to] : job.prompt.replaced) how += (how.empty() ? "" : ", ") + from + " -> " + to;
    for (const std::string& d : job.prompt.dropped) how += (how.empty() ? "" : ", ") + d + " dropped";
    job.warnings.push_back("prompt read as '" + job.prompt.text + "' (" + how + ")");
  }
  if (!job.prompt.unknown.empty()) {
    std::string words;
    for (const std::string& u : job.prompt.unknown) words += (words.empty() ? "'" : ", '") + u + "'";
    job.warnings.push_back("prompt: the model does not know " + words);
  }
  resolve_object(r, objects, job);
  resolve_start(r, model, body, job);
  for (const GoalRequest& g : r.goals) {
    dno::GoalTarget t{g.frame, g.translation, std::nullopt};
    if (g.quaternion) {
      // Normalised, then normalised again by the conversion: the arithmetic of the command line's
      // goals before the job layer, so their outputs kept their bits.
      const body::Mat3 m = xyzw_to_matrix(normalized_quaternion(*g.quaternion));
      t.rotation.emplace();
      std::copy(m.begin(), m.end(), t.rotation->begin());
    }
    job.goals.push_back(t);
  }
  job.options = pipeline_options(model, r.mode, r.dno);
  add_prompt_goals(r, body, job);
  job.segments = diffusion::rollout_segments(r.frames, model.config().context_len, model.config().pred_len);
  return job;
}

}  // namespace hoidini::api
