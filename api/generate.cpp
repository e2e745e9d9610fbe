#include "generate.h"

#include "generation.h"

#include <omp.h>
#include <unistd.h>

#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <set>

#include "animation.h"
#include "animation_json.h"
#include "body/builtin_body.h"
#include "body/rotations.h"
#include "diffusion/sampler.h"
#include "dno/pipeline.h"
#include "geometry/mesh_io.h"
#include "glb_writer.h"
#include "nn/atomic_file.h"
#include "nn/model_file.h"
#include "nn/rng.h"
#include "object_library.h"
#include "repr/features.h"
#include "repr/world_motion.h"

namespace hoidini::api {

namespace {

using nlohmann::json;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr double kDeg = M_PI / 180;
constexpr float kContactOn = 0.5f;  // a decoded contact value above this is a contact
// Keys of the seeded streams derived from the request's seed.

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

double parse_number(const std::string& s, const std::string& what) {
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  HOI_CHECK(ec == std::errc() && end == s.data() + s.size() && std::isfinite(v), what, ": '", s,
            "' is not a finite number");
  return v;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  size_t a = 0;
  for (size_t b; (b = s.find(sep, a)) != std::string::npos; a = b + 1) out.push_back(s.substr(a, b - a));
  out.push_back(s.substr(a));
  return out;
}

// ---- scene files ----

struct SceneReader {
  std::string path;

  [[noreturn]] void fail(const std::string& where, const std::string& why) const {
    HOI_FAIL(path, ": ", where, ": ", why);
  }
  void keys(const json& o, const std::string& where, std::initializer_list<const char*> allowed) const {
    if (!o.is_object()) fail(where, "must be an object");
    for (const auto& [k, v] : o.items()) {
      bool ok = false;
      for (const char* a : allowed) ok = ok || k == a;
      if (!ok) {
        std::string list;
        for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
        fail(where, "unknown key '" + k + "' (expected " + list + ")");
      }
    }
  }
  double number(const json& v, const std::string& where) const {
    if (!v.is_number() || !std::isfinite(v.get<double>())) fail(where, "must be a finite number");
    return v.get<double>();
  }
  template <size_t N>
  std::array<double, N> numbers(const json& v, const std::string& where) const {
    if (!v.is_array() || v.size() != N) fail(where, "must be an array of " + std::to_string(N) + " numbers");
    std::array<double, N> out;
    for (size_t i = 0; i < N; ++i) out[i] = number(v[i], where);
    return out;
  }
};

body::Mat3 quaternion_matrix(const std::array<double, 4>& xyzw) {
  const double n = std::sqrt(xyzw[0] * xyzw[0] + xyzw[1] * xyzw[1] + xyzw[2] * xyzw[2] + xyzw[3] * xyzw[3]);
  const double q[4] = {xyzw[3] / n, xyzw[0] / n, xyzw[1] / n, xyzw[2] / n};
  body::Mat3 r;
  body::quaternion_to_matrix<double>(r.data(), q);
  return r;
}

std::array<double, 4> matrix_quaternion(const body::Mat3& r) {
  double q[4];
  body::matrix_to_quaternion<double>(q, r.data());
  return {q[1], q[2], q[3], q[0]};
}

json scene_json(const diffusion::SceneSpec& s) {
  json corners = json::array();
  for (const auto& c : s.table.corners()) corners.push_back({c[0], c[1], c[2]});
  return {{"table", {{"corners", corners}}},
          {"object",
           {{"translation", s.object->translation}, {"quaternion", matrix_quaternion(s.object->rotation)}}},
          {"start", {{"position", {s.start.x, s.start.y}}, {"yaw_deg", s.start.yaw / kDeg}}}};
}

// ---- outputs ----

api::Animation decode_sample(const body::BodyModel& body, const repr::Normalizer& normalizer,
                             const float* features, int64_t F, const std::array<float, 16>& decode_tfm,
                             const std::string& object) {
  repr::WorldMotion w = repr::world_motion(nn::CView<float>(features, {F, repr::kFeatureDim}),
                                           nn::CView<float>(decode_tfm.data(), {4, 4}), normalizer, body);
  Animation a;
  a.frames = F;
  a.object_name = object;
  a.root_translation = std::move(w.trans);
  a.local_rotations = std::move(w.local_rot);
  a.joint_positions = std::move(w.joints);  // the exported skeleton's: forward kinematics of the rotations
  a.object_translation = std::move(w.object_trans);
  a.object_rotation = std::move(w.object_rot);
  a.contact_points = std::move(w.local_points);
  a.contact.resize(w.contacts.size());
  for (size_t i = 0; i < w.contacts.size(); ++i) a.contact[i] = w.contacts[i] > kContactOn;
  a.validate();
  return a;
}

void write_bytes(const std::string& path, const std::string& bytes) {
  nn::write_file_atomically(path,
                            [&](std::ostream& o) { o.write(bytes.data(), std::streamsize(bytes.size())); });
}


// Fails early, before minutes of work, when DIR cannot be made or written.
void check_out_dir(const std::string& dir) {
  HOI_CHECK(!dir.empty(), "--out DIR is required");
  const fs::path p(dir);
  if (fs::exists(p)) {
    HOI_CHECK(fs::is_directory(p), dir, ": exists and is not a directory");
    HOI_CHECK(access(p.c_str(), W_OK) == 0, dir, ": directory not writable");
    return;
  }
  const fs::path parent = p.has_parent_path() ? p.parent_path() : fs::path(".");
  HOI_CHECK(fs::is_directory(parent), dir, ": cannot create (no directory ", parent.string(), ")");
  HOI_CHECK(access(parent.c_str(), W_OK) == 0, dir, ": cannot create (", parent.string(), " not writable)");
}

// The DNO work of one segment in progress units (DNO or guidance steps); plain sampling's T
// denoiser steps per segment are counted besides.
int64_t work_per_segment(const dno::PipelineOptions& o, int64_t T) {
  if (o.mode == dno::Mode::ClassifierGuidance) return T + 1;  // the unguided reference, then T guided steps
  return (dno::runs_phase1(o.mode) ? o.phase1.steps : 0) + (dno::runs_phase2(o.mode) ? o.phase2.steps : 0);
}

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
  if (mode != dno::Mode::InferenceOnly) {
    const std::array<double, dno::kTerms> w = o.weights.by_term();
    json weights = json::object();
    for (int t = 0; t < dno::kTerms; ++t) weights[dno::term_name(t)] = w[t];
    j["weights"] = weights;
  }
  return j;
}

// An earlier run's sample files that this run did not write (more samples, --keep-phases) would sit
// beside its own as if they belonged to it: they go, and nothing else in the folder is touched.
void remove_stale_samples(const fs::path& dir, const std::vector<std::pair<std::string, std::string>>& written) {
  static const std::regex sample_file(R"(sample_[0-9]+(_phase[01])?\.(json|glb))");
  std::set<std::string> keep;
  for (const auto& f : written) keep.insert(f.first);
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    if (e.is_regular_file() && std::regex_match(name, sample_file) && !keep.count(name)) fs::remove(e.path(), ec);
  }
}

// losses.csv: one row per DNO (or guidance) step and sample, the terms unweighted.
std::string losses_csv(const std::vector<dno::PipelineProgress>& log) {
  std::string csv = "phase,segment,step,sample,lr,loss";
  for (int t = 0; t < dno::kTerms; ++t) csv += std::string(",") + dno::term_name(t);
  csv += ",diff,decorrelation\n";
  char buf[64];
  const auto num = [&](double v) {
    std::snprintf(buf, sizeof buf, ",%.9g", v);
    csv += buf;
  };
  for (const dno::PipelineProgress& p : log)
    for (size_t b = 0; b < p.loss.size(); ++b) {
      csv += p.phase + "," + std::to_string(p.segment) + "," + std::to_string(p.step) + "," + std::to_string(b);
      num(p.lr);
      num(p.loss[b]);
      for (int t = 0; t < dno::kTerms; ++t) num(p.terms[b * dno::kTerms + t]);
      num(p.diff.empty() ? 0.0 : p.diff[b]);
      num(p.decorrelation.empty() ? 0.0 : p.decorrelation[b]);
      csv += "\n";
    }
  return csv;
}

}  // namespace

GoalSpec parse_goal(const std::string& text) {
  const std::string what = "--goal '" + text + "'";
  const std::vector<std::string> parts = split(text, ':');
  HOI_CHECK(parts.size() == 2 || parts.size() == 3, what, ": expected FRAME:X,Y,Z[:QX,QY,QZ,QW]");
  GoalSpec g;
  const std::string& f = parts[0];
  const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), g.frame);
  HOI_CHECK(ec == std::errc() && end == f.data() + f.size() && !f.empty(), what, ": frame '", f,
            "' is not an integer");
  const std::vector<std::string> xyz = split(parts[1], ',');
  HOI_CHECK(xyz.size() == 3, what, ": the position needs 3 comma-separated numbers");
  for (int i = 0; i < 3; ++i) g.translation[i] = parse_number(xyz[i], what);
  if (parts.size() == 3) {
    const std::vector<std::string> q = split(parts[2], ',');
    HOI_CHECK(q.size() == 4, what, ": the quaternion needs 4 comma-separated numbers (x, y, z, w)");
    std::array<double, 4> v;
    double n = 0;
    for (int i = 0; i < 4; ++i) v[i] = parse_number(q[i], what), n += v[i] * v[i];
    n = std::sqrt(n);
    HOI_CHECK(n > 1e-6, what, ": the quaternion is zero");
    for (double& c : v) c /= n;
    g.quaternion = v;
  }
  return g;
}

std::string default_model_path() {
  const char* env = std::getenv("HOIDINI_MODEL");
  return env && *env ? env : HOIDINI_MODEL_DEFAULT;
}

diffusion::SceneSpec read_scene(const std::string& path, const geometry::Mesh& object,
                                std::optional<double> table_height) {
  json j = json::object();
  const SceneReader r{path};
  if (!path.empty()) {
    std::ifstream in(path);
    HOI_CHECK(in, path, ": cannot read the scene file");
    try {
      j = json::parse(in);
    } catch (const json::exception& e) {
      HOI_FAIL(path, ": not valid JSON (", e.what(), ")");
    }
    r.keys(j, "scene", {"table", "object", "start"});
  }
  // The canonical table (geometry::Table::canonical()) unless the file says otherwise.
  using geometry::Table;
  std::array<double, 2> centre{Table::kCanonicalCentre[0], Table::kCanonicalCentre[1]},
      size{Table::kCanonicalSizeX, Table::kCanonicalSizeY};
  double height = Table::kCanonicalCentre[2], yaw = 0;
  if (j.contains("table")) {
    const json& t = j["table"];
    r.keys(t, "table", {"center", "size", "height", "yaw_deg"});
    if (t.contains("center")) centre = r.numbers<2>(t["center"], "table.center");
    if (t.contains("size")) size = r.numbers<2>(t["size"], "table.size");
    if (t.contains("height")) height = r.number(t["height"], "table.height");
    if (t.contains("yaw_deg")) yaw = r.number(t["yaw_deg"], "table.yaw_deg") * kDeg;
    if (size[0] < 0.1 || size[1] < 0.1 || size[0] > 5 || size[1] > 5)
      r.fail("table.size", "each side must be in [0.1, 5] m");
  }
  if (table_height) height = *table_height;
  HOI_CHECK(height >= kMinTableHeight && height <= kMaxTableHeight, "table height ", height,
            " m is outside [", kMinTableHeight, ", ", kMaxTableHeight, "] m");
  diffusion::SceneSpec s{
      geometry::Table::rectangle({centre[0], centre[1], height}, size[0], size[1], yaw), std::nullopt, {}};
  if (j.contains("start")) {
    const json& st = j["start"];
    r.keys(st, "start", {"position", "yaw_deg"});
    if (st.contains("position")) {
      const auto p = r.numbers<2>(st["position"], "start.position");
      s.start.x = p[0], s.start.y = p[1];
    }
    if (st.contains("yaw_deg")) s.start.yaw = r.number(st["yaw_deg"], "start.yaw_deg") * kDeg;
  }
  HOI_CHECK(!s.table.inside_footprint({s.start.x, s.start.y, 0}), "the start position (", s.start.x, ", ",
            s.start.y, ") is under the table");
  if (j.contains("object")) {
    const json& o = j["object"];
    r.keys(o, "object", {"translation", "quaternion", "on_table", "yaw_deg"});
    if (o.contains("translation") == o.contains("on_table"))
      r.fail("object",
             "give exactly one of 'translation' (with 'quaternion') and 'on_table' (with 'yaw_deg')");
    if (o.contains("translation")) {
      if (o.contains("yaw_deg")) r.fail("object", "'yaw_deg' goes with 'on_table'; give 'quaternion'");
      body::ObjectPose pose;
      const auto t = r.numbers<3>(o["translation"], "object.translation");
      pose.translation = {t[0], t[1], t[2]};
      if (o.contains("quaternion")) {
        const auto q = r.numbers<4>(o["quaternion"], "object.quaternion");
        if (std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]) < 1e-6)
          r.fail("object.quaternion", "is zero");
        pose.rotation = quaternion_matrix(q);
      }
      s.object = pose;
    } else {
      if (o.contains("quaternion")) r.fail("object", "'quaternion' goes with 'translation'; give 'yaw_deg'");
      const auto xy = r.numbers<2>(o["on_table"], "object.on_table");
      const double oy = o.contains("yaw_deg") ? r.number(o["yaw_deg"], "object.yaw_deg") * kDeg : 0.0;
      s.object = diffusion::object_on_table(object, s.table, xy[0], xy[1], oy);
    }
  } else {
    s.object = diffusion::default_object_pose(object, s.table, s.start);
  }
  return s;
}

GenerateResult run_generate(const GenerateRequest& req) {
  const Clock::time_point t_start = Clock::now();
  // Everything that can be checked without loading anything first.
  HOI_CHECK(!req.prompt.empty(), "--prompt TEXT is required");
  HOI_CHECK(!req.object.empty(), "--object PATH|NAME is required");
  check_out_dir(req.out_dir);
  HOI_CHECK(req.frames >= 1 && req.frames <= kMaxFrames, "--frames must be in [1, ", kMaxFrames, "], got ",
            req.frames);
  HOI_CHECK(req.samples >= 1 && req.samples <= kMaxSamples, "--samples must be in [1, ", kMaxSamples,
            "], got ", req.samples);
  HOI_CHECK(std::isfinite(req.guidance) && req.guidance >= 0 && req.guidance <= 20,
            "--guidance must be in [0, 20], got ", req.guidance);
  for (const GoalSpec& g : req.goals)
    HOI_CHECK(g.frame >= 0 && g.frame < req.frames, "--goal frame ", g.frame,
              " is outside the output's frames [0, ", req.frames, ")");
  const dno::Mode mode = dno::parse_mode(req.mode);
  check_dno_request(req.dno);

  const std::string model_path = req.model.empty() ? default_model_path() : req.model;
  const std::unique_ptr<GenerationModel> model = load_generation_model(model_path);
  const nn::CphoiConfig& cfg = model->config();
  const repr::Normalizer& normalizer = model->normalizer;
  const int64_t C = cfg.context_len, P = cfg.pred_len, K = req.samples, D = repr::kFeatureDim;
  HOI_CHECK(req.frames > C, "--frames ", req.frames, " leaves no frame to generate after the model's ", C,
            "-frame prefix (use at least ", C + 1, ")");
  for (const GoalSpec& g : req.goals)
    HOI_CHECK(g.frame >= C, "--goal frame ", g.frame, " lies in the model's ", C,
              "-frame start, which is given, not generated (use a frame of at least ", C, ")");

  const std::string mesh_path = object_mesh_path(req.object);
  const geometry::LoadedMesh loaded = geometry::load_mesh(mesh_path);
  const geometry::Mesh& mesh = loaded.mesh;
  HOI_CHECK(mesh.num_faces() > 0, mesh_path, ": the mesh has no faces");
  const diffusion::SceneSpec scene = read_scene(req.scene, mesh, req.table_height);
  const body::BodyModel body = body::load_builtin_body();
  const diffusion::StartState start = diffusion::canonical_start(body, mesh, scene, normalizer, C);
  std::vector<float> prefix(K * C * D), decode_tfm(K * 16);
  for (int64_t k = 0; k < K; ++k) {
    std::copy(start.features.begin(), start.features.end(), prefix.begin() + k * C * D);
    std::copy(start.decode_tfm.begin(), start.decode_tfm.end(), decode_tfm.begin() + k * 16);
  }
  const double t_load = seconds_since(t_start);

  const Clock::time_point t_cond = Clock::now();
  JobCondition condition(*model, req.prompt, mesh, K, req.seed, req.guidance);
  const double t_condition = seconds_since(t_cond);

  // Sampling and noise optimisation.
  const Clock::time_point t_samp = Clock::now();
  const diffusion::Schedule schedule = diffusion::Schedule::cosine(cfg.diffusion_steps);
  const dno::LossScene loss_scene(body, mesh, scene.table, loss_points_seed(req.seed));
  const dno::PipelineOptions popt = pipeline_options(*model, mode, req.dno);
  const int64_t segments = diffusion::rollout_segments(req.frames, C, P), T = cfg.diffusion_steps;
  const int64_t total = segments * (T + work_per_segment(popt, T)) + popt.phase3_steps();
  dno::PipelineHooks hooks;
  hooks.cancelled = req.cancelled;
  int64_t done = 0;
  if (req.progress)
    hooks.progress = [&](const dno::PipelineProgress& p) {
      std::string note = p.phase + " seg " + std::to_string(p.segment + 1) + "/" + std::to_string(p.segments) +
                         " step " + std::to_string(p.step) + "/" + std::to_string(p.steps);
      if (!p.loss.empty()) {
        double mean = 0;
        for (double l : p.loss) mean += l / double(p.loss.size());
        char buf[32];
        std::snprintf(buf, sizeof buf, " loss %.4g", mean);
        note += buf;
      }
      req.progress(++done, total, note);
    };
  std::vector<dno::GoalTarget> goal_targets;
  for (const GoalSpec& g : req.goals) {
    dno::GoalTarget t{g.frame, g.translation, std::nullopt};
    if (g.quaternion) {
      const body::Mat3 r = quaternion_matrix(*g.quaternion);
      t.rotation.emplace();
      std::copy(r.data(), r.data() + 9, t.rotation->begin());
    }
    goal_targets.push_back(t);
  }
  dno::PipelineResult out;
  try {
    out = dno::run_pipeline(condition.segment_model(), schedule, normalizer, loss_scene, nn::CView<float>(prefix.data(), {K, C, D}),
                            nn::CView<float>(decode_tfm.data(), {K, 4, 4}), req.frames, req.seed, goal_targets, popt,
                            hooks);
  } catch (const diffusion::Cancelled&) {
    HOI_FAIL("generation cancelled; nothing was written");
  }
  const double t_sampling = seconds_since(t_samp);

  // Decoding and export, all in memory before anything is written.
  const Clock::time_point t_exp = Clock::now();
  json goals = json::array();
  for (const GoalSpec& g : req.goals)
    goals.push_back({{"frame", g.frame},
                     {"translation", g.translation},
                     {"quaternion", g.quaternion ? json(*g.quaternion) : json(nullptr)}});
  json request = {{"prompt", req.prompt},
                  {"object", req.object},
                  {"scene_file", req.scene.empty() ? json(nullptr) : json(req.scene)},
                  {"frames", req.frames},
                  {"samples", req.samples},
                  {"seed", req.seed},
                  {"guidance", req.guidance},
                  {"mode", req.mode},
                  {"table_height", req.table_height ? json(*req.table_height) : json(nullptr)},
                  {"goals", goals}};
  request.update(req.dno.to_json());
  json provenance = {{"command", "generate"},
                     {"version", HOIDINI_VERSION},
                     {"model",
                      {{"file", fs::path(model_path).filename().string()},
                       {"bytes", model->bytes},
                       {"fnv1a64", hex64(model->fnv1a64)}}},
                     {"seed", req.seed},
                     {"request", request},
                     {"scene", scene_json(scene)},
                     {"sampler",
                      {{"method", "ddim"},
                       {"eta", 0},
                       {"steps", cfg.diffusion_steps},
                       {"guidance", req.guidance},
                       {"segments", segments},
                       {"context_len", C},
                       {"pred_len", P}}},
                     {"threads", omp_get_max_threads()},
                     {"dno", dno_json(mode, popt, segments)},
                     {"goals_applied", mode != dno::Mode::InferenceOnly}};
  const geometry::Table& table = scene.table;
  const geometry::Scene object_scene(mesh);
  const MetricScene metric_scene{&body, &object_scene, &loss_scene, &normalizer};
  std::vector<std::pair<std::string, std::string>> files;  // name, bytes
  json run_metrics = json::array();
  // One output of sample k: its animation, metrics and files under `name`.
  const auto add_output = [&](const diffusion::Rollout<float>& r, int64_t k, const std::string& name,
                              const dno::ContactPlan* plan) {
    const Animation anim = decode_sample(body, normalizer, r.features.data() + k * req.frames * D, req.frames,
                                         start.decode_tfm, req.object);
    const json metrics = metrics_json(output_metrics(metric_scene, r, k, nn::CView<float>(start.decode_tfm.data(), {4, 4}),
                                                     plan, out.goals, !req.goals.empty(), C));
    json prov = provenance;
    prov["sample"] = k;
    json tfms = json::array();
    for (int64_t s = 0; s < segments; ++s)
      tfms.push_back(std::vector<float>(r.root_tfms.begin() + (k * segments + s) * 16,
                                        r.root_tfms.begin() + (k * segments + s + 1) * 16));
    prov["root_transforms"] = tfms;
    const std::vector<uint8_t> glb = encode_glb(body, anim, &mesh, {StaticMesh{"table", table.mesh()}});
    files.emplace_back(name + ".json", animation_to_json(anim, "builtin", metrics, prov).dump() + "\n");
    files.emplace_back(name + ".glb", std::string(glb.begin(), glb.end()));
    run_metrics.push_back({{"output", name}, {"metrics", metrics}});
  };
  const dno::ContactPlan* plan = out.plan ? &*out.plan : nullptr;
  for (int64_t k = 0; k < K; ++k) {
    const std::string name = "sample_" + std::to_string(k);
    add_output(out.final, k, name, plan);
    if (req.keep_phases && mode != dno::Mode::InferenceOnly) {
      add_output(out.phase0, k, name + "_phase0", nullptr);
      if (out.phase1) add_output(*out.phase1, k, name + "_phase1", nullptr);
    }
  }
  files.emplace_back("losses.csv", losses_csv(out.log));
  const double t_export = seconds_since(t_exp);
  GenerateResult result;
  json phases = json::object();
  for (const auto& [phase, sec] : out.seconds) phases[phase + "_s"] = sec;
  result.timings = {{"load_s", t_load},  {"condition_s", t_condition}, {"sampling_s", t_sampling},
                    {"phases", phases},  {"export_s", t_export},       {"total_s", seconds_since(t_start)}};
  result.metrics = run_metrics;
  json run = provenance;
  run["metrics"] = run_metrics;
  run["timings"] = result.timings;
  files.emplace_back("run.json", run.dump(2) + "\n");

  // Write; on failure, remove what this run wrote (and DIR when it made it).
  const fs::path dir(req.out_dir);
  const bool made_dir = !fs::exists(dir);
  try {
    if (made_dir) fs::create_directory(dir);
    for (const auto& [name, bytes] : files) {
      write_bytes((dir / name).string(), bytes);
      result.files.push_back((dir / name).string());
    }
  } catch (const std::exception& e) {
    std::error_code ec;
    for (const std::string& f : result.files) fs::remove(f, ec);
    if (made_dir) fs::remove(dir, ec);
    HOI_FAIL(req.out_dir, ": cannot write the results (", e.what(), ")");
  }
  remove_stale_samples(dir, files);
  return result;
}

}  // namespace hoidini::api
