// api::Generator with a tiny random-weight model (the shipped one is exercised through the command
// line in test_dno_modes.cpp): the results in memory (names, animation JSON, GLB, metrics, the
// losses table, provenance without command or path), the hooks (progress counts the job's steps as
// dno::pipeline_steps computes them; cancellation stops within one step and returns nothing), the
// checks in the model's, library's and scene's terms, a start from a sequence's frames, warnings,
// and concurrent jobs giving the bytes of jobs run one at a time.
#include <gtest/gtest.h>

#include <omp.h>

#include <map>
#include <thread>

#include "generator.h"
#include "nn/init.h"
#include "nn/model_file.h"
#include "repr/features.h"
#include "repr/normalizer.h"
#include "output_folder.h"
#include "support/assets.h"
#include "support/generate_fixture.h"
#include "support/meshes.h"
#include "support/train_fixture.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

using nlohmann::json;

const api::Generator& generator() {
  static const std::unique_ptr<api::Generator> g = [] {
    const std::string path = work_dir("generator") + "/tiny.safetensors";
    write_tiny_model(path, 11);
    return std::make_unique<api::Generator>(api::load_generation_model(path), builtin_body(),
                                            api::ObjectLibrary::open(library_dir()));
  }();
  return *g;
}

api::GenerationRequest request() {
  api::GenerationRequest r;
  r.prompt = "a person lifts the mug";
  r.object.library = "mug";
  r.frames = 40;
  r.seed = 3;
  r.dno.steps = std::array<int64_t, 2>{2, 3};
  r.dno.grasp_refine = 2;
  return r;
}

std::string text_of(const api::SampleOutput& o) { return o.json.dump(); }

TEST(Generator, RunsAJobInMemory) {
  api::GenerationRequest r = request();
  r.frames = 120;  // 15 + 2 segments of 100, cut
  r.samples = 2;
  r.keep_phases = true;
  std::vector<api::JobProgress> steps;
  api::JobHooks hooks;
  hooks.progress = [&](const api::JobProgress& p) { steps.push_back(p); };
  const api::GenerationResult res = generator().run(r, hooks);
  std::vector<std::string> names;
  for (const api::SampleOutput& o : res.outputs) names.push_back(o.name);
  EXPECT_EQ(names, (std::vector<std::string>{"sample_0", "sample_0_phase0", "sample_0_phase1", "sample_1",
                                             "sample_1_phase0", "sample_1_phase1"}));
  for (const api::SampleOutput& o : res.outputs) {
    EXPECT_EQ(o.json["format"], "hoidini-animation");
    EXPECT_EQ(o.json["frames"], 120);
    EXPECT_EQ(o.animation.frames, 120);
    EXPECT_EQ(o.glb.substr(0, 4), "glTF");
    EXPECT_EQ(o.json["metrics"]["jitter"].get<double>(), o.quality.metrics.jitter);
    EXPECT_EQ(o.json["provenance"]["sample"], o.sample);
    EXPECT_EQ(o.json["object"]["mesh"], "mug");
    EXPECT_EQ(o.json["object"]["mesh_scale"], 1.0);
  }
  // Per segment 8 denoiser steps, 2 + 3 DNO steps; then 2 of phase 3.
  const int64_t total = 2 * (8 + 2 + 3) + 2;
  ASSERT_EQ(int64_t(steps.size()), total);
  // The work weighs a denoiser step 1/16 and a phase-3 step 1/8 of a DNO step (dno::step_cost).
  const double work = 2 * (8.0 / 16 + 2 + 3) + 2.0 / 8;
  for (size_t i = 0; i < steps.size(); ++i) {
    EXPECT_EQ(steps[i].done, int64_t(i) + 1);
    EXPECT_EQ(steps[i].total, total);
    EXPECT_NEAR(steps[i].work_total, work, 1e-12);
    const double before = i ? steps[i - 1].work : 0;
    EXPECT_NEAR(steps[i].work - before, dno::step_cost(steps[i].phase), 1e-12) << "step " << i;
  }
  EXPECT_NEAR(steps.back().work, work, 1e-12);
  EXPECT_NEAR(steps[7].work, 8.0 / 16, 1e-12) << "the first segment's plain sampling";
  EXPECT_EQ(steps[0].phase, dno::Phase::Sampling);
  EXPECT_EQ(steps[7].step, 8);
  EXPECT_EQ(steps[8].segment, 1) << "phase 0 of the second segment";
  EXPECT_EQ(steps[16].phase, dno::Phase::ObjectDno);
  EXPECT_EQ(steps[16].loss.size(), 2u) << "per sample";
  EXPECT_EQ(steps[20].phase, dno::Phase::HumanDno);
  EXPECT_EQ(steps.back().phase, dno::Phase::GraspRefine);
  // The losses table: the DNO and phase-3 steps, one row per step and sample.
  ASSERT_EQ(int64_t(res.log.size()), total - 16);
  const std::string csv = api::losses_csv(res.log);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 2 * (total - 16));
  EXPECT_EQ(csv.rfind("phase3,0,2,1,", std::string::npos) != std::string::npos, true) << csv.substr(csv.size() - 200);
  // Provenance: what produced it, never a command or a folder.
  const json& p = res.provenance;
  EXPECT_FALSE(p.contains("command"));
  EXPECT_EQ(p["seed"], 3);
  EXPECT_EQ(p["threads"], omp_get_max_threads());
  EXPECT_EQ(p["model"]["file"], "tiny.safetensors");
  EXPECT_EQ(p["request"]["object"], json({{"library", "mug"}}));
  EXPECT_EQ(p["request"]["seed"], "3");
  EXPECT_EQ(p["request"]["frames"], 120);
  EXPECT_EQ(p["dno"]["phase1"]["steps"], 2);
  EXPECT_EQ(p["warnings"], json::array());
  EXPECT_EQ(res.outputs[0].json["provenance"]["root_transforms"].size(), 2u);
  EXPECT_NE(res.outputs[0].glb, res.outputs[3].glb) << "the samples differ";
}

TEST(Generator, CancelStopsWithinOneStepAndReturnsNothing) {
  api::GenerationRequest r = request();
  r.dno.steps = std::array<int64_t, 2>{50, 50};
  r.dno.grasp_refine = 5;
  // 8 denoiser steps, then phase 1's 50 (9-58), phase 2's 50 (59-108), phase 3's 5 (109-113); then
  // classifier guidance's 8 denoiser and 9 guidance steps.
  for (const auto& [mode, at] : std::vector<std::pair<dno::Mode, int64_t>>{{dno::Mode::Hoidini, 3},
                                                                            {dno::Mode::Hoidini, 12},
                                                                            {dno::Mode::Hoidini, 70},
                                                                            {dno::Mode::Hoidini, 110},
                                                                            {dno::Mode::ClassifierGuidance, 12}}) {
    r.mode = mode;
    api::CancelToken cancel;
    dno::Phase phase = dno::Phase::Sampling;
    int64_t after = 0;
    api::JobHooks hooks;
    hooks.cancel = &cancel;
    hooks.progress = [&](const api::JobProgress& p) {
      if (cancel.cancelled()) ++after;
      if (p.done == at) cancel.cancel(), phase = p.phase;
    };
    try {
      generator().run(r, hooks);
      ADD_FAILURE() << "not cancelled at " << at;
    } catch (const api::JobError& e) {
      EXPECT_EQ(e.kind(), api::ErrorKind::Cancelled) << e.what();
    }
    EXPECT_EQ(after, 0) << "steps run after the cancel at step " << at << " (" << dno::phase_name(phase) << ")";
  }
}

// The fields check() finds in a request changed by `change`.
std::vector<std::string> check_fields(const std::function<void(api::GenerationRequest&)>& change) {
  api::GenerationRequest r = request();
  change(r);
  std::vector<std::string> out;
  for (const api::FieldViolation& v : generator().check(r)) out.push_back(v.field);
  return out;
}

TEST(Generator, ChecksTheRequestInTheModelsLibrarysAndScenesTerms) {
  using R = api::GenerationRequest;
  using V = std::vector<std::string>;
  EXPECT_EQ(check_fields([](R&) {}), V{});
  EXPECT_EQ(check_fields([](R& r) { r.frames = 15; }), V{"frames"}) << "no frame after the 15-frame start";
  EXPECT_EQ(check_fields([](R& r) { r.goals = {{5, {0, 0.5, 0.8}}}; }), V{"goals[0].frame"});
  EXPECT_EQ(check_fields([](R& r) { r.object.library = "teapot"; }), V{"object.library"});
  EXPECT_EQ(check_fields([](R& r) { r.scene.start = api::StartPoseRequest{.position = std::array{0.0, 0.6}}; }),
            V{"scene.start.position"});
  EXPECT_EQ(check_fields([](R& r) { r.scene.object = api::ObjectPlacement{.on_table = std::array{2.0, 0.6}}; }),
            V{"scene.object.onTable"});
  EXPECT_EQ(check_fields([](R& r) {
              r.start.sequence = std::make_shared<data::Sequence>(simple_sequence(builtin_body(), "s", "mug", true, 20, 1));
              r.start.first_frame = 10;
            }),
            V{"start.firstFrame"});
  EXPECT_EQ(check_fields([](R& r) { r.frames = 0; }), V{"frames"}) << "validate() first";
  // run() refuses with the same violations.
  R bad = request();
  bad.frames = 15;
  try {
    generator().run(bad);
    ADD_FAILURE() << "ran";
  } catch (const api::JobError& e) {
    EXPECT_EQ(e.kind(), api::ErrorKind::InvalidArgument);
    ASSERT_EQ(e.violations().size(), 1u);
    EXPECT_EQ(e.violations()[0].field, "frames");
  }
}

TEST(Generator, StartsFromASequencesFramesInItsScene) {
  const data::Sequence seq = simple_sequence(builtin_body(), "s", "mug", true, 60, 2);
  api::GenerationRequest r = request();
  r.start.sequence = std::make_shared<const data::Sequence>(seq);
  r.start.first_frame = 5;
  r.mode = dno::Mode::InferenceOnly;
  r.dno = {};
  const api::GenerationResult res = generator().run(r);
  const api::Animation& a = res.outputs[0].animation;
  for (int64_t f = 0; f < 15; ++f)
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(a.root_translation[f * 3 + c], seq.trans[(f + 5) * 3 + c], 1e-4) << "frame " << f;
  EXPECT_EQ(res.provenance["scene"]["start"], json({{"sequence", "s"}, {"first_frame", 5}}));
  EXPECT_EQ(res.provenance["request"]["start"], json({{"sequence", "s"}, {"firstFrame", 5}}));
  for (int c = 0; c < 4; ++c)
    EXPECT_NEAR(res.provenance["scene"]["table"]["corners"][c][2].get<double>(), seq.table[3 * c + 2], 1e-9);
}

TEST(Generator, SaysWhatItGuessedAndWhatTheModeIgnores) {
  // A 10 cm box written in millimetres.
  const geometry::Mesh box = box_mesh({50, 50, 50});
  std::string obj;
  for (int64_t v = 0; v < box.num_vertices(); ++v)
    obj += "v " + std::to_string(box.vertex(v)[0]) + " " + std::to_string(box.vertex(v)[1]) + " " +
           std::to_string(box.vertex(v)[2] + 50) + "\n";
  for (size_t f = 0; f < box.faces.size(); f += 3)
    obj += "f " + std::to_string(box.faces[f] + 1) + " " + std::to_string(box.faces[f + 1] + 1) + " " +
           std::to_string(box.faces[f + 2] + 1) + "\n";
  api::GenerationRequest r = request();
  r.object = {"", api::mesh_object_from_memory(obj, "obj", "box_mm.obj")};
  r.mode = dno::Mode::InferenceOnly;
  r.dno = {};
  r.dno.contact_refit = 10;
  const api::GenerationResult res = generator().run(r);
  ASSERT_EQ(res.warnings.size(), 2u) << testing::PrintToString(res.warnings);
  EXPECT_NE(res.warnings[0].find("dno.contactRefit has no effect in mode inference_only"), std::string::npos);
  EXPECT_NE(res.warnings[1].find("box_mm.obj"), std::string::npos);
  EXPECT_NE(res.warnings[1].find("millimetres"), std::string::npos);
  const json& o = res.outputs[0].json["object"];
  EXPECT_EQ(o["mesh"], "box_mm.obj");
  EXPECT_EQ(o["mesh_units"], "millimetres");
  EXPECT_EQ(o["mesh_scale"], 0.001);
  EXPECT_EQ(res.provenance["request"]["object"]["mesh"]["units"], "millimetres");
  EXPECT_EQ(res.provenance["warnings"], json(res.warnings));
  // The object rests on the table in metres: its base 0.75 m up, not 75.
  EXPECT_NEAR(o["translation"][0][2].get<double>(), 0.75, 1e-3);
}

TEST(Generator, ConcurrentJobsGiveTheBytesOfJobsRunOneAtATime) {
  api::GenerationRequest a = request(), b = request();
  a.threads = b.threads = 1;
  b.seed = 4;
  b.object.library = "bottle";
  const api::GenerationResult ra = generator().run(a), rb = generator().run(b);
  EXPECT_EQ(ra.provenance["threads"], 1);
  api::GenerationResult ca, cb;
  std::thread ta([&] { ca = generator().run(a); }), tb([&] { cb = generator().run(b); });
  ta.join();
  tb.join();
  EXPECT_EQ(text_of(ca.outputs[0]), text_of(ra.outputs[0]));
  EXPECT_EQ(ca.outputs[0].glb, ra.outputs[0].glb);
  EXPECT_EQ(text_of(cb.outputs[0]), text_of(rb.outputs[0]));
  EXPECT_EQ(api::losses_csv(cb.log), api::losses_csv(rb.log));
  EXPECT_NE(text_of(ca.outputs[0]), text_of(cb.outputs[0]));
}

// A tiny model whose contact features decode low (the normaliser's mean for them -1.25, where some
// of its samples plan a contact and some do not): some noise candidates miss.
const api::Generator& shy_generator() {
  static const std::unique_ptr<api::Generator> g = [] {
    const std::string path = work_dir("generator") + "/shy.safetensors";
    const nn::CphoiConfig cfg = tiny_generate_config();
    nn::ParamStore<float> params(nn::cphoi_layout(cfg));
    nn::init_default(params, 11);
    std::vector<float> mean(repr::kFeatureDim, 0.f), sd(repr::kFeatureDim, 1.f);
    for (int64_t i = 0; i < repr::kContacts.size; ++i) mean[repr::kContacts.begin + i] = -1.25f;
    nn::SafeTensorsWriter w;
    repr::Normalizer(mean, sd).write_to(w);
    nn::write_model(path, cfg, params, {{"purpose", "test fixture"}}, std::move(w));
    return std::make_unique<api::Generator>(api::load_generation_model(path), builtin_body(),
                                            api::ObjectLibrary::open(library_dir()));
  }();
  return *g;
}

// Whether sample k of an output has a contact label on in its generated frames.
bool has_contact(const json& j) {
  const json& on = j["contacts"]["on"];
  for (size_t f = 15; f < on.size(); ++f)
    for (const json& v : on[f])
      if (v.get<int>() == 1) return true;
  return false;
}

TEST(Generator, KeepsTheFirstNoiseCandidateThatPlansAContact) {
  api::GenerationRequest r = request();
  r.samples = 4;
  r.keep_phases = true;
  r.dno.contact_candidates = 6;
  const auto noise_of = [](const api::GenerationResult& res) {
    std::map<int64_t, std::pair<int64_t, uint64_t>> n;  // sample -> (tried, seed)
    for (const api::SampleOutput& o : res.outputs)
      n[o.sample] = {o.json["provenance"]["noise"]["candidates_tried"], o.json["provenance"]["noise"]["seed"]};
    return n;
  };
  const api::GenerationResult res = shy_generator().run(r);
  EXPECT_EQ(res.provenance["dno"]["contact_candidates"], 6);
  const auto noise = noise_of(res);
  int redrawn = 0, found = 0;
  for (const api::SampleOutput& o : res.outputs) {
    if (o.name.find("_phase0") == std::string::npos) continue;
    const auto [tried, seed] = noise.at(o.sample);
    redrawn += tried > 1;
    // The kept candidate's plain sample (phase 0, decoded by the export) plans a contact; when no
    // candidate did, the seed's own noise is kept.
    const bool kept = seed == dno::candidate_seed(3, tried - 1);
    found += kept;
    EXPECT_EQ(has_contact(o.json), kept) << o.name << " tried " << tried;
    if (!kept) {
      EXPECT_EQ(seed, 3u) << o.name;
    }
  }
  EXPECT_GT(redrawn, 0) << "the fixture should make some sample redraw";
  EXPECT_GT(found, 0);
  // With fewer candidates a sample that needed more falls back to the seed's noise after trying
  // them all (none of the earlier ones plans a contact); the others keep theirs.
  r.dno.contact_candidates = 2;
  const auto fewer = noise_of(shy_generator().run(r));
  for (const auto& [k, n] : noise) {
    if (n.first <= 2) {
      EXPECT_EQ(fewer.at(k), n) << "sample " << k;
    } else {
      EXPECT_EQ(fewer.at(k), (std::pair<int64_t, uint64_t>{2, 3})) << "sample " << k;
    }
  }
  // Off (1 candidate): every sample keeps the seed's noise.
  r.dno.contact_candidates = 1;
  for (const api::SampleOutput& o : shy_generator().run(r).outputs)
    EXPECT_EQ(o.json["provenance"]["noise"]["seed"], 3) << o.name;
}

TEST(Generator, WhatThePromptAsksBecomesGoals) {
  api::GenerationRequest r = request();
  r.prompt = "lift the mug and put it back";
  const api::GenerationResult res = generator().run(r);
  EXPECT_EQ(res.provenance["prompt_reading"]["understood"]["end"], "at_start");
  // frames = 40: the start's 28 still frames leave the goals at 28 and 35 and the last frame's
  EXPECT_EQ(res.provenance["goals_from_prompt"], 3);
  EXPECT_EQ(res.outputs[0].json["metrics"]["goal_frames"], 3);
  EXPECT_EQ(res.provenance["dno"]["release_from"], 32) << "the last 8 frames";
  EXPECT_NE(res.warnings.back().find("put it back"), std::string::npos);
  // Not with goals of the request's own, nor in plain sampling.
  r.goals = {{30, {0.1, 0.5, 0.8}}};
  EXPECT_EQ(generator().run(r).provenance["goals_from_prompt"], 0);
  r.goals.clear();
  // A move: where to, as understood, and its goals.
  r.prompt = "slide the mug 12 cm to the left";
  const api::GenerationResult moved = generator().run(r);
  const auto& understood = moved.provenance["prompt_reading"]["understood"];
  EXPECT_EQ(understood["relocate"], true);
  EXPECT_EQ(understood["direction"], "left");
  EXPECT_NEAR(understood["distance_m"].get<double>(), 0.12, 1e-12);
  EXPECT_EQ(moved.provenance["goals_from_prompt"], 3);
  EXPECT_NE(moved.warnings.back().find("move it left"), std::string::npos) << moved.warnings.back();
  r.mode = dno::Mode::InferenceOnly;
  r.dno = {};
  EXPECT_EQ(generator().run(r).provenance["goals_from_prompt"], 0);
}

}  // namespace
}  // namespace hoidini::test
