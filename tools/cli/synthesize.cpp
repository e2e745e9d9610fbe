#include "synthesize.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>

#include "animation.h"
#include "data/sequence.h"
#include "data/synth_labels.h"
#include "data/synth_motion.h"
#include "geometry/mesh_io.h"
#include "geometry/scene.h"
#include "glb_writer.h"
#include "nn/atomic_file.h"
#include "nn/check.h"
#include "nn/rng.h"
#include "object_library.h"

namespace hoidini::cli {

namespace {

using nlohmann::json;
namespace fs = std::filesystem;

struct Job {
  data::Action action;
  api::LibraryObject object;
  int64_t variant = 0;
  uint64_t seed = 0;
};

struct Done {
  data::Sequence sequence;
  eval::Metrics metrics;
  std::string error;
};

// The split of a job, fixed by its seed: the same sequence always lands in the same split.
std::string split_of(uint64_t seed, double val, double test) {
  const double u = nn::counter_uniform(seed, 0x5b1177);
  return u < test ? "test" : u < test + val ? "val" : "train";
}

api::Animation sequence_animation(const data::SynthMotion& m, const data::Sequence& s) {
  api::Animation a;
  a.fps = s.fps;
  a.frames = s.frames();
  const int64_t F = a.frames, J = body::kJoints;
  a.root_translation = s.trans;
  a.joint_positions = s.joints;
  a.local_rotations.resize(F * J * 9);
  for (int64_t f = 0; f < F; ++f)
    std::copy(m.poses[f].local.begin(), m.poses[f].local.end(), a.local_rotations.begin() + f * J * 9);
  a.object_name = s.object;
  a.object_translation = s.object_trans;
  a.object_rotation = s.object_rot;
  a.contact.resize(s.contacts.size());
  for (size_t i = 0; i < s.contacts.size(); ++i) a.contact[i] = s.contacts[i] > 0.5f;
  a.contact_points = s.local_points;
  return a;
}

double mean(double sum, int64_t n) {
  return n > 0 ? sum / double(n) : 0;
}

}  // namespace

SynthesizeResult run_synthesize(const SynthesizeRequest& req, const body::BodyModel& body,
                                const api::ObjectLibrary& library, const QualityGates& gates) {
  HOI_CHECK(!req.out_dir.empty(), "--out is required");
  HOI_CHECK(!fs::exists(req.out_dir) || (fs::is_directory(req.out_dir) && fs::is_empty(req.out_dir)), req.out_dir,
            ": already exists and is not an empty folder");
  HOI_CHECK(req.per_pair >= 1 && req.per_pair <= 10000, "--per-pair must be in [1, 10000], got ", req.per_pair);
  HOI_CHECK(req.val_fraction >= 0 && req.test_fraction >= 0 && req.val_fraction + req.test_fraction < 1,
            "--val and --test must be fractions summing to less than 1");
  HOI_CHECK(req.min_frames >= 0 && req.min_frames <= 4000, "--min-frames must be in [0, 4000], got ", req.min_frames);
  HOI_CHECK(req.knees >= 0 && req.knees <= 1.5, "--knees must be in [0, 1.5], got ", req.knees);
  // The training library by default; held-out objects only when asked for by name.
  std::vector<api::LibraryObject> objects;
  if (req.objects.empty())
    for (const api::LibraryObject& o : library.objects()) {
      if (!o.held_out) objects.push_back(o);
    }
  for (const std::string& name : req.objects) objects.push_back(library.at(name));
  std::vector<data::Action> actions;
  for (const std::string& a : req.actions) actions.push_back(data::parse_action(a));
  if (actions.empty()) actions.assign(data::kActions.begin(), data::kActions.end());

  // Meshes and their scenes, once per object (read-only, shared by the threads).
  std::map<std::string, const geometry::Mesh*> meshes;
  std::map<std::string, std::unique_ptr<geometry::Scene>> scenes;
  for (const api::LibraryObject& o : objects) {
    meshes[o.name] = &library.mesh(o.name);
    scenes[o.name] = std::make_unique<geometry::Scene>(*meshes[o.name]);
  }
  std::vector<Job> jobs;
  for (data::Action a : actions)
    for (const api::LibraryObject& o : objects)
      if (data::action_fits(a, o.kind))
        for (int64_t v = 0; v < req.per_pair; ++v) {
          const uint64_t key =
              nn::splitmix64(req.seed ^ nn::splitmix64(std::hash<std::string>{}(o.name) + 31 * int(a)));
          jobs.push_back({a, o, v, nn::splitmix64(key + uint64_t(v))});
        }
  HOI_CHECK(!jobs.empty(), "no action fits the objects asked for");

  const fs::path out(req.out_dir);
  const fs::path tmp = out.parent_path().empty() ? fs::path(out.filename().string() + ".partial")
                                                 : out.parent_path() / (out.filename().string() + ".partial");
  fs::remove_all(tmp);
  data::Dataset dataset = data::Dataset::create(tmp.string());
  std::vector<Done> done(jobs.size());
  std::vector<std::string> skipped;
  std::atomic<int64_t> finished{0};
  std::mutex progress_mutex;
  try {
    // Each sequence on one thread (the jobs are many and independent); nested library parallelism off.
#pragma omp parallel for schedule(dynamic, 1)
    for (int64_t j = 0; j < int64_t(jobs.size()); ++j) {
      const Job& job = jobs[j];
      Done& d = done[j];
      try {
        data::SynthOptions options;
        options.action = job.action;
        options.seed = job.seed;
        options.min_frames = req.min_frames;
        options.knees = req.knees;
        const std::string& name = job.object.name;
        const data::SynthMotion m = data::make_synth_motion(body, *meshes.at(name), job.object.kind, options);
        data::SequenceLabels labels;
        labels.id = std::string(data::action_name(job.action)) + "_" + name + "_" + std::to_string(job.variant);
        labels.object = name;
        labels.prompt = data::synth_prompt(job.action, job.object.kind, m.side, job.seed >> 7);
        d.sequence = data::synth_sequence(body, *scenes.at(name), m, labels);
        d.metrics = data::sequence_metrics(body, *scenes.at(name), d.sequence);
        if (req.glb) {
          const std::vector<uint8_t> glb = api::encode_glb(body, sequence_animation(m, d.sequence), meshes.at(name),
                                                      {api::StaticMesh{"table", m.table.mesh()}});
          nn::write_file_atomically((tmp / (labels.id + ".glb")).string(), [&](std::ostream& o) {
            o.write(reinterpret_cast<const char*>(glb.data()), std::streamsize(glb.size()));
          });
        }
      } catch (const std::exception& e) {
        d.error = e.what();
      }
      const int64_t n = ++finished;
      if (req.progress) {
        std::lock_guard<std::mutex> lock(progress_mutex);
        req.progress(n, int64_t(jobs.size()));
      }
    }
    // A scene that found no valid motion in its tries is left out and listed; more than 2 % of them
    // means the generator is broken, not unlucky.
    for (size_t j = 0; j < jobs.size(); ++j)
      if (done[j].error.empty()) {
        // A held-out object is for evaluation only: all its sequences are test.
        dataset.add(done[j].sequence, jobs[j].object.held_out
                                          ? "test"
                                          : split_of(jobs[j].seed, req.val_fraction, req.test_fraction));
      } else {
        skipped.push_back(done[j].error);
      }
    HOI_CHECK(double(skipped.size()) <= 0.02 * double(jobs.size()), skipped.size(), " of ", jobs.size(),
              " sequences failed, e.g. ", skipped.front());
    dataset.write_index();
  } catch (...) {
    fs::remove_all(tmp);
    throw;
  }

  // The gates: means over the lifted frames of the whole set (as eval/metrics.h weighs them), also
  // per action, where a regression shows first.
  struct Tally {
    int64_t sequences = 0, pen_n = 0, flo_n = 0;
    double pen = 0, flo = 0, skate = 0, max_skate = 0;
    void add(const eval::Metrics& m) {
      ++sequences;
      pen += m.penetration_mm * double(m.penetration_frames);
      pen_n += m.penetration_frames;
      flo += m.floating_mm * double(m.floating_frames);
      flo_n += m.floating_frames;
      skate += m.foot_skate_cm;
      max_skate = std::max(max_skate, m.foot_skate_cm);
    }
    double penetration() const { return mean(pen, pen_n); }
    double floating() const { return mean(flo, flo_n); }
    double foot_skate() const { return mean(skate, sequences); }
    json to_json() const {
      return {{"sequences", sequences},
              {"penetration_mm", penetration()},
              {"penetrating_frames", pen_n},
              {"floating_mm", floating()},
              {"foot_skate_cm", foot_skate()}};
    }
  };
  Tally all;
  std::map<std::string, Tally> per_action;
  json per_object = json::object(), splits = json::object();
  for (size_t j = 0; j < jobs.size(); ++j) {
    if (!done[j].error.empty()) continue;
    all.add(done[j].metrics);
    per_action[data::action_name(jobs[j].action)].add(done[j].metrics);
    per_object[jobs[j].object.name] = per_object.value(jobs[j].object.name, 0) + 1;
  }
  // The sequences that penetrate deepest, to look at first.
  std::vector<size_t> order;
  for (size_t j = 0; j < jobs.size(); ++j)
    if (done[j].error.empty()) order.push_back(j);
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) {
    return done[a].metrics.penetration_mm > done[b].metrics.penetration_mm;
  });
  json worst = json::array();
  for (size_t k = 0; k < std::min<size_t>(5, order.size()); ++k) {
    const eval::Metrics& m = done[order[k]].metrics;
    if (m.penetration_frames == 0) break;
    int64_t deepest = 0;
    for (size_t f = 0; f < m.frames.size(); ++f)
      if (m.frames[f].depth_mm > m.frames[deepest].depth_mm) deepest = int64_t(f);
    worst.push_back({{"id", done[order[k]].sequence.id},
                     {"penetration_mm", m.penetration_mm},
                     {"frames", m.penetration_frames},
                     {"deepest_frame", deepest},
                     {"deepest_mm", m.frames[deepest].depth_mm}});
  }
  json actions_json = json::object();
  for (const auto& [name, t] : per_action) actions_json[name] = t.to_json();
  for (const auto& e : dataset.entries()) splits[e.split] = splits.value(e.split, 0) + 1;
  SynthesizeResult r;
  r.gates_passed = all.penetration() < gates.max_penetration_mm && all.floating() < gates.max_floating_mm &&
                   all.foot_skate() < gates.max_foot_skate_cm;
  r.summary = {{"sequences", dataset.entries().size()},
               {"skipped", skipped},
               {"actions", actions_json},
               {"objects", per_object},
               {"splits", splits},
               {"deepest_penetrations", worst},
               {"gates",
                {{"penetration_mm", {{"mean", all.penetration()}, {"frames", all.pen_n}, {"limit", gates.max_penetration_mm}}},
                 {"floating_mm", {{"mean", all.floating()}, {"frames", all.flo_n}, {"limit", gates.max_floating_mm}}},
                 {"foot_skate_cm", {{"mean", all.foot_skate()}, {"max", all.max_skate}, {"limit", gates.max_foot_skate_cm}}},
                 {"passed", r.gates_passed}}}};
  nn::write_file_atomically((tmp / "summary.json").string(), [&](std::ostream& o) { o << r.summary.dump(1) << '\n'; });
  if (fs::exists(out)) fs::remove(out);  // empty, checked above
  fs::rename(tmp, out);
  return r;
}

}  // namespace hoidini::cli
