#include "eval_command.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "body/builtin_body.h"
#include "data/sequence.h"
#include "data/synth_labels.h"
#include "diffusion/start_state.h"
#include "generate.h"
#include "generation.h"
#include "geometry/mesh_io.h"
#include "nn/atomic_file.h"
#include "nn/rng.h"
#include "object_library.h"
#include "repr/features.h"
#include "repr/world_motion.h"

namespace hoidini::api {

namespace {

using nlohmann::json;
namespace fs = std::filesystem;
constexpr int64_t D = repr::kFeatureDim, J = body::kJoints, A = body::kAnchors;
constexpr size_t kMetrics = 7;
const char* const kMetricNames[kMetrics] = {
    "penetration_mm", "floating_mm", "contact_distance_mm", "anchor_surface_mm", "goal_error_cm",
    "foot_skate_cm",  "jitter"};

std::array<double, kMetrics> metric_values(const eval::Metrics& m) {
  return {m.penetration_mm, m.floating_mm, m.contact_distance_mm, m.anchor_surface_mm, m.goal_error_cm,
          m.foot_skate_cm,  m.jitter};
}

// Prompt adherence (scripts/measure_prompts.py's definitions): the least distance from the head to
// the object's vertices; the largest tilt of the object's up axis; the wrist nearer to the object's
// bounding-box centre over the frames where it is 3 cm above its start ("none" if never).
struct Adherence {
  double head_distance_m = 0, max_tilt_deg = 0;
  std::string carrying_hand = "none";
};

Adherence adherence(const repr::WorldMotion& d, const geometry::Mesh& mesh) {
  Adherence a;
  a.head_distance_m = std::numeric_limits<double>::infinity();
  const geometry::Bounds box = geometry::bounds(mesh);
  const geometry::Vec3d c = box.center();
  double start_low = 0, left = 0, right = 0;
  int64_t lifted = 0;
  for (int64_t f = 0; f < d.frames; ++f) {
    const float* r = d.object_rot.data() + f * 9;
    const float* t = d.object_trans.data() + f * 3;
    const float* head = d.joints.data() + (f * J + body::kHead) * 3;
    double low = std::numeric_limits<double>::infinity();
    for (int64_t v = 0; v < mesh.num_vertices(); ++v) {
      const float* p = mesh.vertex(v);
      double w[3];
      for (int k = 0; k < 3; ++k) w[k] = r[3 * k] * p[0] + r[3 * k + 1] * p[1] + r[3 * k + 2] * p[2] + t[k];
      a.head_distance_m = std::min(a.head_distance_m, std::hypot(w[0] - head[0], w[1] - head[1], w[2] - head[2]));
      low = std::min(low, w[2]);
    }
    a.max_tilt_deg = std::max(a.max_tilt_deg, std::acos(std::clamp(double(r[8]), -1.0, 1.0)) * 180 / M_PI);
    if (f == 0) start_low = low;
    if (low > start_low + 0.03) {
      double centre[3];
      for (int k = 0; k < 3; ++k) centre[k] = r[3 * k] * c[0] + r[3 * k + 1] * c[1] + r[3 * k + 2] * c[2] + t[k];
      const float* lw = d.joints.data() + (f * J + body::kLeftWrist) * 3;
      const float* rw = d.joints.data() + (f * J + body::kRightWrist) * 3;
      left += std::hypot(lw[0] - centre[0], lw[1] - centre[1], lw[2] - centre[2]);
      right += std::hypot(rw[0] - centre[0], rw[1] - centre[1], rw[2] - centre[2]);
      ++lifted;
    }
  }
  if (lifted) a.carrying_hand = left < right ? "left" : "right";
  return a;
}

// The mean distance of the joints of two motions over frames [first, F) (metres).
double motion_distance(const repr::WorldMotion& a, const repr::WorldMotion& b, int64_t first) {
  double sum = 0;
  int64_t n = 0;
  for (int64_t f = first; f < a.frames; ++f)
    for (int64_t j = 0; j < J; ++j, ++n) {
      const float* p = a.joints.data() + (f * J + j) * 3;
      const float* q = b.joints.data() + (f * J + j) * 3;
      sum += std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]);
    }
  return n ? sum / double(n) : 0.0;
}

// Frames [0, F) of a sequence.
data::Sequence cut(const data::Sequence& s, int64_t F) {
  data::Sequence c = s;
  c.pose.resize(F * J * 3);
  c.trans.resize(F * 3);
  c.joints.resize(F * J * 3);
  c.object_rot.resize(F * 9);
  c.object_trans.resize(F * 3);
  c.contacts.resize(F * A);
  c.local_points.resize(F * A * 3);
  return c;
}

// What is gathered per row of the table (a mode, or the data).
struct Row {
  std::vector<std::array<double, kMetrics>> metrics;
  int64_t drink_n = 0, drink_ok = 0, pour_n = 0, pour_ok = 0, hand_n = 0, hand_ok = 0;
  std::vector<double> diversity;  // per sequence: the mean distance over seed pairs
  void add_adherence(const data::DatasetEntry& e, const Adherence& a) {
    if (e.action == "drink") ++drink_n, drink_ok += a.head_distance_m <= 0.15;
    if (e.action == "pour") ++pour_n, pour_ok += a.max_tilt_deg > 60;
    if (e.hand == "left" || e.hand == "right") ++hand_n, hand_ok += a.carrying_hand == e.hand;
  }
};

json mean_std(const std::vector<double>& v) {
  if (v.empty()) return {{"mean", nullptr}, {"std", nullptr}, {"n", 0}};
  double m = 0, s = 0;
  for (double x : v) m += x / double(v.size());
  for (double x : v) s += (x - m) * (x - m) / double(v.size());
  return {{"mean", m}, {"std", std::sqrt(s)}, {"n", v.size()}};
}

json row_json(const Row& r) {
  json j = json::object();
  for (size_t k = 0; k < kMetrics; ++k) {
    std::vector<double> v;
    for (const auto& m : r.metrics) v.push_back(m[k]);
    j[kMetricNames[k]] = mean_std(v);
  }
  const auto frac = [](int64_t ok, int64_t n) { return json{{"ok", ok}, {"n", n}}; };
  j["adherence"] = {{"drink", frac(r.drink_ok, r.drink_n)},
                    {"pour", frac(r.pour_ok, r.pour_n)},
                    {"hand", frac(r.hand_ok, r.hand_n)}};
  j["diversity_m"] = mean_std(r.diversity);
  return j;
}

std::string cell(const json& ms, int digits = 1) {
  if (ms["mean"].is_null()) return "–";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f ± %.*f", digits, ms["mean"].get<double>(), digits, ms["std"].get<double>());
  return buf;
}

std::string fraction(const json& f) {
  if (f["n"].get<int64_t>() == 0) return "–";
  return std::to_string(f["ok"].get<int64_t>()) + "/" + std::to_string(f["n"].get<int64_t>());
}

// A sequence to evaluate: its dataset and entry, and whether its object is held out of training.
struct Job {
  const data::Dataset* dataset = nullptr;
  data::DatasetEntry entry;
  bool held_out = false;
};

// Up to `limit` entries of a split, taken round-robin over their objects (so every object counts).
std::vector<Job> pick(const std::vector<Job>& entries, int64_t limit) {
  std::map<std::string, std::vector<Job>> by_object;
  for (const Job& e : entries) by_object[e.entry.object].push_back(e);
  std::vector<Job> out;
  for (size_t i = 0; static_cast<int64_t>(out.size()) < limit; ++i) {
    bool any = false;
    for (auto& [name, list] : by_object)
      if (i < list.size() && static_cast<int64_t>(out.size()) < limit) out.push_back(list[i]), any = true;
    if (!any) break;
  }
  return out;
}

}  // namespace

EvalResult run_eval(const EvalRequest& req) {
  HOI_CHECK(!req.data_dir.empty(), "--data DIR is required");
  HOI_CHECK(!req.out_dir.empty(), "--out DIR is required");
  HOI_CHECK(req.limit >= 1 && req.limit <= 10000, "--sequences must be in [1, 10000], got ", req.limit);
  HOI_CHECK(req.seeds >= 1 && req.seeds <= 16, "--seeds must be in [1, 16], got ", req.seeds);
  HOI_CHECK(req.frames >= 2 && req.frames <= kMaxFrames, "--frames must be in [2, ", kMaxFrames, "], got ", req.frames);
  check_dno_request(req.dno);
  std::vector<dno::Mode> modes;
  if (req.modes.empty()) modes.assign(dno::kModes.begin(), dno::kModes.end());
  for (const std::string& name : req.modes) {
    const dno::Mode m = dno::parse_mode(name);
    HOI_CHECK(std::find(modes.begin(), modes.end(), m) == modes.end(), "--modes: '", name, "' is listed twice");
    modes.push_back(m);
  }
  const fs::path out_dir(req.out_dir);
  HOI_CHECK(!fs::exists(out_dir) || fs::is_directory(out_dir), req.out_dir, ": exists and is not a directory");
  // One or more datasets (comma-separated); the library says which objects are held out.
  std::vector<data::Dataset> datasets;
  for (size_t a = 0; a <= req.data_dir.size();) {
    const size_t b = std::min(req.data_dir.find(',', a), req.data_dir.size());
    HOI_CHECK(b > a, "--data: an empty directory name in '", req.data_dir, "'");
    datasets.push_back(data::Dataset::open(req.data_dir.substr(a, b - a)));
    a = b + 1;
  }
  std::set<std::string> held_out_objects;
  for (const LibraryObject& o : library_objects())
    if (o.held_out) held_out_objects.insert(o.name);
  std::vector<Job> all;
  for (const data::Dataset& d : datasets)
    for (const data::DatasetEntry& e : d.split(req.split)) all.push_back({&d, e, held_out_objects.count(e.object) > 0});
  const std::vector<Job> entries = pick(all, req.limit);
  HOI_CHECK(!entries.empty(), req.data_dir, ": no sequence in split '", req.split, "'");

  const std::unique_ptr<GenerationModel> model = load_generation_model(req.model.empty() ? default_model_path() : req.model);
  const int64_t C = model->config().context_len, T = model->config().diffusion_steps;
  HOI_CHECK(req.frames > C, "--frames ", req.frames, " leaves no frame to generate after the model's ", C,
            "-frame start (use at least ", C + 1, ")");
  for (const Job& j : entries)
    HOI_CHECK(j.entry.frames > C, j.dataset->dir(), ": sequence ", j.entry.id, " has ", j.entry.frames,
              " frames, fewer than the ", C + 1, " a job needs");
  const repr::Normalizer& normalizer = model->normalizer;
  const body::BodyModel body = body::load_builtin_body();
  const diffusion::Schedule schedule = diffusion::Schedule::cosine(T);

  // The table's rows over every sequence ([0]) and over those of held-out objects ([1]).
  std::array<Row, 2> data_row;
  std::array<std::vector<Row>, 2> rows{std::vector<Row>(modes.size()), std::vector<Row>(modes.size())};
  int64_t held_out_sequences = 0;
  json sequences = json::array();
  const int64_t total = static_cast<int64_t>(entries.size()) * req.seeds * static_cast<int64_t>(modes.size());
  int64_t done = 0;
  for (const Job& job : entries) {
    const data::DatasetEntry& e = job.entry;
    const data::Sequence seq = job.dataset->load(e);
    const int groups = job.held_out ? 2 : 1;  // the rows a result goes into
    held_out_sequences += job.held_out;
    const int64_t F = std::min(req.frames, seq.frames());
    const geometry::Mesh mesh = geometry::load_mesh(object_mesh_path(seq.object)).mesh;
    const geometry::Scene object_scene(mesh);
    std::array<geometry::Vec3d, 4> corners;
    for (int c = 0; c < 4; ++c) corners[c] = {seq.table[3 * c], seq.table[3 * c + 1], seq.table[3 * c + 2]};
    const geometry::Table table(corners);
    const dno::LossScene loss_scene(body, mesh, table, loss_points_seed(0));
    const MetricScene metric_scene{&body, &object_scene, &loss_scene, &normalizer};
    const diffusion::StartState start = diffusion::start_from_sequence(seq, 0, C, normalizer);
    const nn::CView<float> prefix(start.features.data(), {1, C, D}), tfm(start.decode_tfm.data(), {1, 4, 4});
    // The data's object position at the last output frame is the requested goal, location only (as
    // CHOIS's end-position condition; the error is measured on the position): with the rotation as
    // well, its geodesic angle in radians outweighed the squared translation in metres and the object
    // ended 1.3 cm off instead of 0.3 (docs/results.md).
    dno::GoalTarget goal{F - 1, {}, std::nullopt};
    for (int k = 0; k < 3; ++k) goal.translation[k] = seq.object_trans[(F - 1) * 3 + k];

    const data::Sequence window = cut(seq, F);
    const eval::Metrics dm = data::sequence_metrics(body, object_scene, window);
    repr::WorldMotion data_motion;
    data_motion.frames = F;
    data_motion.joints = window.joints;
    data_motion.object_rot = window.object_rot;
    data_motion.object_trans = window.object_trans;
    const Adherence data_adherence = adherence(data_motion, mesh);
    for (int g = 0; g < groups; ++g) {
      data_row[g].metrics.push_back(metric_values(dm));
      data_row[g].add_adherence(e, data_adherence);
    }
    json seq_json = {{"id", e.id}, {"data_dir", job.dataset->dir()}, {"prompt", e.prompt}, {"object", e.object}, {"held_out", job.held_out},
                     {"frames", F}, {"data", metrics_json(dm)}, {"outputs", json::array()}};

    std::vector<std::vector<repr::WorldMotion>> per_mode(modes.size());
    for (int64_t seed = 0; seed < req.seeds; ++seed) {
      JobCondition condition(*model, seq.prompt, mesh, 1, static_cast<uint64_t>(seed), 3.0);
      for (size_t m = 0; m < modes.size(); ++m) {
        const dno::PipelineOptions options = pipeline_options(*model, modes[m], req.dno);
        const dno::PipelineResult r = dno::run_pipeline(condition.segment_model(), schedule, normalizer, loss_scene,
                                                        prefix, tfm, F, static_cast<uint64_t>(seed), {goal}, options);
        const eval::Metrics om = output_metrics(metric_scene, r.final, 0, nn::CView<float>(start.decode_tfm.data(), {4, 4}),
                                                r.plan ? &*r.plan : nullptr, r.goals, true, C);
        per_mode[m].push_back(repr::world_motion(nn::CView<float>(r.final.features.data(), {F, D}),
                                                 nn::CView<float>(start.decode_tfm.data(), {4, 4}), normalizer, body));
        const Adherence a = adherence(per_mode[m].back(), mesh);
        for (int g = 0; g < groups; ++g) {
          rows[g][m].metrics.push_back(metric_values(om));
          rows[g][m].add_adherence(e, a);
        }
        seq_json["outputs"].push_back({{"mode", dno::mode_name(modes[m])},
                                       {"seed", seed},
                                       {"metrics", metrics_json(om)},
                                       {"head_distance_m", a.head_distance_m},
                                       {"max_tilt_deg", a.max_tilt_deg},
                                       {"carrying_hand", a.carrying_hand}});
        if (req.progress)
          req.progress(++done, total, e.id + " seed " + std::to_string(seed) + " " + dno::mode_name(modes[m]));
      }
    }
    for (size_t m = 0; m < modes.size(); ++m) {
      double sum = 0;
      int64_t pairs = 0;
      for (size_t a = 0; a < per_mode[m].size(); ++a)
        for (size_t b = a + 1; b < per_mode[m].size(); ++b, ++pairs) sum += motion_distance(per_mode[m][a], per_mode[m][b], C);
      if (pairs)
        for (int g = 0; g < groups; ++g) rows[g][m].diversity.push_back(sum / double(pairs));
    }
    sequences.push_back(seq_json);
  }

  EvalResult result;
  std::vector<std::string> names = {"data"};
  for (dno::Mode m : modes) names.push_back(dno::mode_name(m));
  const auto summary = [&](int g) {
    json j = {{"data", row_json(data_row[g])}};
    for (size_t m = 0; m < modes.size(); ++m) j[dno::mode_name(modes[m])] = row_json(rows[g][m]);
    if (j.contains("hoidini") && j.contains("inference_only") && !j["inference_only"]["floating_mm"]["mean"].is_null() &&
        j["inference_only"]["floating_mm"]["mean"].get<double>() > 0 && !j["hoidini"]["floating_mm"]["mean"].is_null())
      j["floating_ratio_hoidini_vs_inference_only"] =
          j["hoidini"]["floating_mm"]["mean"].get<double>() / j["inference_only"]["floating_mm"]["mean"].get<double>();
    return j;
  };
  const auto table = [&](const json& sum) {
    std::string t =
        "| | penetration (mm) | floating (mm) | contact (mm) | anchor-surface (mm) | goal (cm) | "
        "foot skate (cm) | jitter (m/s³) | drink | pour | hand | diversity (m) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const std::string& n : names) {
      const json& r = sum[n];
      t += "| " + n + " | " + cell(r["penetration_mm"]) + " | " + cell(r["floating_mm"]) + " | " +
           (n == "data" ? "–" : cell(r["contact_distance_mm"])) + " | " +
           (n == "data" ? "–" : cell(r["anchor_surface_mm"])) + " | " +
           (n == "data" ? "–" : cell(r["goal_error_cm"], 2)) + " | " + cell(r["foot_skate_cm"], 2) + " | " +
           cell(r["jitter"], 0) + " | " + fraction(r["adherence"]["drink"]) + " | " +
           fraction(r["adherence"]["pour"]) + " | " + fraction(r["adherence"]["hand"]) + " | " +
           cell(r["diversity_m"], 3) + " |\n";
    }
    return t;
  };
  result.summary = summary(0);
  result.table = table(result.summary);
  json held_out = nullptr;
  if (held_out_sequences > 0) {
    held_out = summary(1);
    result.table += "\nHeld-out objects (" + std::to_string(held_out_sequences) + " of " +
                    std::to_string(entries.size()) + " sequences):\n\n" + table(held_out);
  }

  json run = {
      {"command", "eval"},
      {"version", HOIDINI_VERSION},
      {"model", {{"file", fs::path(model->path).filename().string()}, {"fnv1a64", hex64(model->fnv1a64)}}},
      {"data", req.data_dir},
      {"split", req.split},
      {"sequences", entries.size()},
      {"seeds", req.seeds},
      {"frames", req.frames},
      {"modes", std::vector<std::string>(names.begin() + 1, names.end())},
      {"threads", omp_get_max_threads()},
      {"summary", result.summary},
      {"held_out_sequences", held_out_sequences},
      {"summary_held_out", held_out},
      {"per_sequence", sequences}};
  run.update(req.dno.to_json());
  fs::create_directories(out_dir);
  for (const auto& [name, text] : {std::pair<std::string, std::string>{"eval.json", run.dump(2) + "\n"},
                                   std::pair<std::string, std::string>{"eval.md", result.table}}) {
    const std::string path = (out_dir / name).string();
    nn::write_file_atomically(path, [&](std::ostream& o) { o << text; });
    result.files.push_back(path);
  }
  return result;
}

}  // namespace hoidini::api
