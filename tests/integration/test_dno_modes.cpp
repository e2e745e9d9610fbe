// The generation modes of `hoidini generate --mode` (core/dno/pipeline.h) on the shipped embedded
// model, each with a check of what makes it that mode, at a few DNO steps:
//   inference_only       its sample is phase 0's, byte for byte;
//   hoidini              body from phase 2, object and contacts from phase 1 (the merge), and the
//                        phases optimise their own loss lists (losses.csv);
//   phase2_only          its object is phase 0's;
//   phase 3              only the arms' and fingers' rotations change (hoidini, phase2_only);
//   single_phase         one pass with both loss lists;
//   nn_contacts          its contact points are the (reachable) template vertices nearest to the
//                        phase-1 body's anchors, in the object's rest frame of the phase-1 pose
//                        (spec 16.3 fixed);
//   classifier_guidance  lowers the loss against plain sampling.
// Progress reports and cancellation are tested on the generator (test_generator.cpp), determinism
// with DNO in test_generate.cpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "body/builtin_body.h"
#include "body/pose.h"
#include "body/rotations.h"
#include "body/skinning.h"
#include "dno/objective.h"
#include "geometry/mesh_io.h"
#include "support/commands.h"
#include "support/generate_fixture.h"
#include "support/assets.h"

namespace hoidini::test {
namespace {

using nlohmann::json;
constexpr int64_t A = body::kAnchors;

std::string run_mode(const std::string& name, const std::string& args) {
  const std::string dir = fresh_dir("dno_modes", name);
  const CommandResult r = run_command(std::string(HOIDINI_CLI) +
                                      " generate --prompt 'a person picks up the mug and drinks from it' --object mug "
                                      "--seed 4 --out " +
                                      dir + " " + args);
  EXPECT_EQ(r.code, 0) << r.out;
  return dir;
}

json read_json(const std::string& path) { return json::parse(read_all(path)); }

// losses.csv as rows of named columns.
std::vector<std::map<std::string, std::string>> read_csv(const std::string& path) {
  std::istringstream in(read_all(path));
  std::string line;
  std::getline(in, line);
  std::vector<std::string> header;
  std::stringstream hs(line);
  for (std::string c; std::getline(hs, c, ',');) header.push_back(c);
  std::vector<std::map<std::string, std::string>> rows;
  while (std::getline(in, line)) {
    std::stringstream ls(line);
    std::map<std::string, std::string> row;
    size_t i = 0;
    for (std::string c; std::getline(ls, c, ',') && i < header.size();) row[header[i++]] = c;
    EXPECT_EQ(i, header.size()) << line;
    rows.push_back(row);
  }
  return rows;
}

double num(const std::map<std::string, std::string>& row, const std::string& col) { return std::stod(row.at(col)); }

// The rules that give frames another frame's grasp (phase 3's hold, dno/contact_hold.h; the hand
// that takes the object before it moves): the contact labels `on` [F][60] equal `before`'s, but
// where a hand's labels changed they were fewer before and are now that hand's labels in another
// frame of `before`. Returns, per frame, whether a hand's labels changed.
std::vector<bool> expect_labels_held(const json& on, const json& before) {
  std::vector<bool> changed(on.size(), false);
  EXPECT_EQ(on.size(), before.size());
  const int64_t H = body::kAnchorsPerHand;
  auto hand = [H](const json& labels, int h) {
    return std::vector<int>(labels.begin() + h * H, labels.begin() + (h + 1) * H);
  };
  auto count = [](const std::vector<int>& v) { return std::count(v.begin(), v.end(), 1); };
  for (size_t f = 0; f < std::min(on.size(), before.size()); ++f)
    for (int h = 0; h < 2; ++h) {
      const std::vector<int> now = hand(on[f], h), was = hand(before[f], h);
      if (now == was) continue;
      changed[f] = true;
      EXPECT_LT(count(was), count(now)) << "frame " << f << " hand " << h << " lost labels";
      bool found = false;
      for (const json& other : before) found = found || hand(other, h) == now;
      EXPECT_TRUE(found) << "frame " << f << " hand " << h << " holds no other frame's labels";
    }
  return changed;
}

TEST(DnoModes, InferenceOnlyIsPhaseZeroByteForByte) {
  const std::string plain = run_mode("plain", "--mode inference_only");
  const std::string full = run_mode("full", "--mode hoidini --dno-steps 2,2 --grasp-refine 2 --keep-phases");
  EXPECT_EQ(read_all(plain + "/sample_0.glb"), read_all(full + "/sample_0_phase0.glb"));
  EXPECT_NE(read_all(plain + "/sample_0.glb"), read_all(full + "/sample_0.glb")) << "DNO changed nothing";
  EXPECT_EQ(read_csv(plain + "/losses.csv").size(), 0u) << "no optimisation, no rows";
  EXPECT_EQ(read_json(plain + "/sample_0.json")["provenance"]["goals_applied"], false);
}

// The merge as the paper has it: without the object rest (dno/object_rest.h, test_dno), which would
// replace phase 1's resting frames.
TEST(DnoModes, HoidiniMergesPhaseTwosBodyWithPhaseOnesObject) {
  const std::string dir = run_mode("hoidini", "--dno-steps 4,5 --grasp-refine 3 --keep-phases --object-rest off");
  const json fin = read_json(dir + "/sample_0.json"), p1 = read_json(dir + "/sample_0_phase1.json"),
             p0 = read_json(dir + "/sample_0_phase0.json");
  EXPECT_EQ(fin["object"], p1["object"]);
  const std::vector<bool> held = expect_labels_held(fin["contacts"]["on"], p1["contacts"]["on"]);
  const json &on1 = p1["contacts"]["on"], &points = fin["contacts"]["object_points"];
  for (size_t f = 0; f < on1.size(); ++f) {
    if (held[f]) continue;
    EXPECT_EQ(points[f], p1["contacts"]["object_points"][f]) << "frame " << f << " (no refit ran)";
  }
  EXPECT_NE(fin["root_translation"], p1["root_translation"]) << "the body is phase 2's";
  EXPECT_NE(p1["object"], p0["object"]) << "phase 1 optimised the object";
  const auto rows = read_csv(dir + "/losses.csv");
  ASSERT_EQ(rows.size(), 12u) << "4 phase-1, 5 phase-2 and 3 phase-3 steps, one sample";
  for (size_t i = 0; i < rows.size(); ++i) {
    const auto& r = rows[i];
    const bool phase1 = r.at("phase") == "phase1";
    EXPECT_EQ(r.at("phase"), i < 4 ? "phase1" : i < 9 ? "phase2" : "phase3");
    EXPECT_EQ(num(r, "segment"), 0);
    const double object_terms = num(r, "goal") + num(r, "static") + num(r, "object_table");
    const double human_terms = num(r, "contact") + num(r, "jitter");
    EXPECT_EQ(phase1 ? human_terms : object_terms, 0) << r.at("phase") << " step " << r.at("step");
    EXPECT_GT(phase1 ? object_terms : human_terms, 0) << r.at("phase") << " step " << r.at("step");
  }
  const json& dno = fin["provenance"]["dno"];
  EXPECT_EQ(dno["mode"], "hoidini");
  EXPECT_EQ(dno["phase1"]["steps"], 4);
  EXPECT_EQ(dno["phase2"]["steps"], 5);
  EXPECT_EQ(dno["phase2"]["perturb_scale"], 1e-5);
  EXPECT_EQ(dno["phase2"]["decorrelate"], 10);
  EXPECT_EQ(dno["phase3"]["steps"], 3);
  EXPECT_EQ(dno["phase3"]["penetration_weight"], 2.0);
}

// Phase 3, the grasp refinement (dno/grasp_refine.h): against the same job without it, only the
// arms' and fingers' rotations change (shoulders, elbows, wrists, fingers: joints 16..51), the
// contact labels stay but in frames without contact that take another frame's grasp (the hold,
// contact_hold.h), the points follow the hand (a refit after step 50), and the contact term falls
// towards fixed targets.
TEST(DnoModes, GraspRefineChangesOnlyTheArmsAndFingers) {
  const json without =
      read_json(run_mode("no_refine", "--dno-steps 2,4 --grasp-refine 0") + "/sample_0.json");
  const std::string dir = run_mode("refine", "--dno-steps 2,4 --grasp-refine 60");
  const json with = read_json(dir + "/sample_0.json");
  EXPECT_EQ(with["root_translation"], without["root_translation"]);
  EXPECT_EQ(with["object"], without["object"]);
  expect_labels_held(with["contacts"]["on"], without["contacts"]["on"]);
  EXPECT_NE(with["contacts"]["object_points"], without["contacts"]["object_points"])
      << "the refit moved points";
  const json &rw = with["joint_rotations"]["axis_angle"], &ro = without["joint_rotations"]["axis_angle"];
  int64_t moved = 0;
  for (size_t f = 0; f < rw.size(); ++f)
    for (int j = 0; j < body::kJoints; ++j)
      if (j < 16)
        EXPECT_EQ(rw[f][j], ro[f][j]) << "frame " << f << " joint " << j;
      else
        moved += rw[f][j] != ro[f][j];
  EXPECT_GT(moved, 0);
  std::vector<std::map<std::string, std::string>> phase3;
  for (const auto& r : read_csv(dir + "/losses.csv"))
    if (r.at("phase") == "phase3") phase3.push_back(r);
  ASSERT_EQ(phase3.size(), 60u);
  // Steps 1 and 50 share the targets (the refit comes after step 50).
  EXPECT_LT(num(phase3[49], "contact"), num(phase3[0], "contact"));
  EXPECT_EQ(with["provenance"]["dno"]["phase3"]["steps"], 60);
  EXPECT_FALSE(without["provenance"]["dno"].contains("phase3"));
}

// The contact refit reaches the output: its object points are phase 2's refit ones where a refit
// ran (same anchors on), phase 1's where none did.
TEST(DnoModes, ContactRefitWritesItsPointsIntoTheOutput) {
  const std::string refit =
      run_mode("refit", "--dno-steps 2,6 --contact-refit 3 --grasp-refine 0 --keep-phases");
  const std::string fixed =
      run_mode("fixed", "--dno-steps 2,6 --contact-refit 0 --grasp-refine 0 --keep-phases");
  const json r = read_json(refit + "/sample_0.json"), f = read_json(fixed + "/sample_0.json"),
             p1 = read_json(fixed + "/sample_0_phase1.json");
  EXPECT_EQ(read_json(refit + "/sample_0_phase1.json")["contacts"], p1["contacts"]) << "phase 1 is the same";
  const std::vector<bool> held = expect_labels_held(f["contacts"]["on"], p1["contacts"]["on"]);
  for (size_t k = 0; k < held.size(); ++k)
    if (!held[k])
      EXPECT_EQ(f["contacts"]["object_points"][k], p1["contacts"]["object_points"][k]) << "frame " << k;
  EXPECT_EQ(r["contacts"]["on"], f["contacts"]["on"]) << "the refit moves points, not labels";
  EXPECT_NE(r["contacts"]["object_points"], f["contacts"]["object_points"]);
  EXPECT_EQ(r["provenance"]["dno"]["phase2"]["contact_refit_every"], 3);
  EXPECT_EQ(f["provenance"]["dno"]["phase2"]["contact_refit_every"], 0);
}

TEST(DnoModes, Phase2OnlyKeepsPhaseZerosObject) {
  const std::string dir =
      run_mode("phase2_only", "--mode phase2_only --dno-steps 1,4 --grasp-refine 2 --keep-phases --object-rest off");
  const json fin = read_json(dir + "/sample_0.json"), p0 = read_json(dir + "/sample_0_phase0.json");
  EXPECT_EQ(fin["object"], p0["object"]);
  EXPECT_NE(fin["root_translation"], p0["root_translation"]);
  const auto rows = read_csv(dir + "/losses.csv");
  ASSERT_EQ(rows.size(), 6u);
  for (size_t i = 0; i < rows.size(); ++i) EXPECT_EQ(rows[i].at("phase"), i < 4 ? "phase2" : "phase3");
}

TEST(DnoModes, SinglePhaseOptimisesBothListsAtOnce) {
  const std::string dir = run_mode("single", "--mode single_phase --dno-steps 4,1");
  const auto rows = read_csv(dir + "/losses.csv");
  ASSERT_EQ(rows.size(), 4u);
  for (const auto& r : rows) {
    EXPECT_EQ(r.at("phase"), "single");
    EXPECT_GT(num(r, "goal") + num(r, "static"), 0);
    EXPECT_GT(num(r, "jitter"), 0);
  }
  const json dno = read_json(dir + "/sample_0.json")["provenance"]["dno"];
  EXPECT_TRUE(dno.contains("phase1"));
  EXPECT_FALSE(dno.contains("phase2"));
}

// The quaternion (x, y, z, w) of an animation JSON as a matrix.
body::Mat3 matrix_of(const json& q) {
  const double wxyz[4] = {q[3].get<double>(), q[0].get<double>(), q[1].get<double>(), q[2].get<double>()};
  body::Mat3 r;
  body::quaternion_to_matrix<double>(r.data(), wxyz);
  return r;
}

TEST(DnoModes, NearestNeighbourContactsAreTheTemplateVerticesNearestToPhaseOnesAnchors) {
  const std::string dir = run_mode("nn", "--mode nn_contacts --dno-steps 3,2 --keep-phases");
  const json fin = read_json(dir + "/sample_0.json"), p1 = read_json(dir + "/sample_0_phase1.json");
  const body::BodyModel& model = builtin_body();
  // The template's reachable vertices as the losses build them (the library mug decimated to 3000
  // faces, its cavity left out).
  const geometry::Mesh mug = geometry::load_mesh(std::string(HOIDINI_SOURCE_DIR) + "/assets/objects/mug.ply").mesh;
  const dno::LossScene scene(model, mug, geometry::Table::canonical(), 0);
  const nn::CView<float> tmpl = scene.contact_view();
  ASSERT_LT(tmpl.shape[0], scene.object_template.num_vertices()) << "the cavity's vertices are left out";
  const body::SkinSet anchors(model, std::vector<int32_t>(model.anchors.begin(), model.anchors.end()));
  const int64_t F = p1["frames"].get<int64_t>();
  int64_t checked = 0;
  for (int64_t f = 15; f < F; f += 7) {
    body::Pose pose;
    for (int j = 0; j < body::kJoints; ++j) pose.set_rotation(j, matrix_of(p1["joint_rotations"]["quaternion"][f][j]));
    const json& rt = p1["root_translation"][f];
    pose.root = {rt[0].get<double>(), rt[1].get<double>(), rt[2].get<double>()};
    const std::vector<body::Vec3> x = body::skin_vertices(anchors, body::world_pose(model, pose));
    const body::Mat3 r = matrix_of(p1["object"]["quaternion"][f]);
    const json& t = p1["object"]["translation"][f];
    for (int a = 0; a < A; ++a) {
      // The anchor in the object's rest frame, R^T (x - t), and its nearest template vertex.
      const double d[3] = {x[a][0] - t[0].get<double>(), x[a][1] - t[1].get<double>(), x[a][2] - t[2].get<double>()};
      double p[3];
      for (int c = 0; c < 3; ++c) p[c] = r[c] * d[0] + r[3 + c] * d[1] + r[6 + c] * d[2];
      double best = std::numeric_limits<double>::infinity();
      for (int64_t v = 0; v < tmpl.shape[0]; ++v) {
        const float* q = tmpl.data + 3 * v;
        best = std::min(best, std::hypot(p[0] - q[0], p[1] - q[1], p[2] - q[2]));
      }
      const json& got = fin["contacts"]["object_points"][f][a];
      const double g[3] = {got[0].get<double>(), got[1].get<double>(), got[2].get<double>()};
      double on_template = std::numeric_limits<double>::infinity();
      for (int64_t v = 0; v < tmpl.shape[0]; ++v) {
        const float* q = tmpl.data + 3 * v;
        on_template = std::min(on_template, std::hypot(g[0] - q[0], g[1] - q[1], g[2] - q[2]));
      }
      EXPECT_LT(on_template, 1e-5) << "frame " << f << " anchor " << a << ": not a reachable template vertex";
      EXPECT_LT(std::hypot(g[0] - p[0], g[1] - p[1], g[2] - p[2]), best + 1e-4) << "frame " << f << " anchor " << a;
      ++checked;
    }
  }
  EXPECT_GT(checked, 0);
  // The contact values stay phase 1's; phase 3 would move the baseline's points, so it does not run.
  EXPECT_EQ(fin["contacts"]["on"], p1["contacts"]["on"]);
  EXPECT_FALSE(fin["provenance"]["dno"].contains("phase3"));
}

TEST(DnoModes, ClassifierGuidanceLowersTheLossAgainstPlainSampling) {
  const std::string dir = run_mode("cg", "--mode classifier_guidance --frames 215");
  const auto rows = read_csv(dir + "/losses.csv");
  ASSERT_EQ(rows.size(), 18u) << "per segment: plain sampling's loss, then the model's T = 8 guided steps";
  // Per segment, from the same noise and history: the guided sample (the last step) against plain
  // sampling (step 0), on the same loss lists.
  for (int seg = 0; seg < 2; ++seg) {
    const auto& plain = rows[seg * 9];
    const auto& guided = rows[seg * 9 + 8];
    ASSERT_EQ(num(plain, "step"), 0);
    ASSERT_EQ(num(guided, "step"), 8);
    EXPECT_EQ(num(plain, "segment"), seg);
    EXPECT_LT(num(guided, "loss"), 0.9 * num(plain, "loss")) << "segment " << seg;
  }
  EXPECT_EQ(read_json(dir + "/sample_0.json")["provenance"]["dno"]["cg_scale"], 2.0);
}

// Issue 5's goal target on the shipped model: a requested object pose at the last frame (on the
// table, 22 cm to the left of where the object starts) is met within 1 cm. The object is phase 1's
// (the merge), so phase 2 runs only a few steps here.
TEST(DnoModes, RequestedGoalIsMetWithinOneCentimetre) {
  const std::string dir = run_mode("goal", "--goal 114:-0.05,0.5,0.76 --dno-steps 200,2 --grasp-refine 0");
  const json j = read_json(dir + "/sample_0.json");
  const json& t = j["object"]["translation"][114];
  const double err = std::hypot(t[0].get<double>() + 0.05, t[1].get<double>() - 0.5, t[2].get<double>() - 0.76);
  EXPECT_LT(err, 0.01) << t;
  EXPECT_NEAR(j["metrics"]["goal_error_cm"].get<double>(), 100 * err, 1e-3);
  EXPECT_EQ(j["metrics"]["goal_frames"], 1);
  EXPECT_EQ(j["provenance"]["goals_applied"], true);
  // Plain sampling misses it by far.
  const json p0 = read_json(run_mode("goal_plain", "--goal 114:-0.05,0.5,0.76 --mode inference_only") +
                            "/sample_0.json");
  EXPECT_GT(p0["metrics"]["goal_error_cm"].get<double>(), 5);
}

// `hoidini eval` on a small synthetic set: the table, eval.json's structure, and one-line errors.
TEST(DnoModes, EvalWritesTheTableAgainstTheData) {
  const std::string root = fresh_dir("dno_modes", "eval");
  const CommandResult syn = run_command(std::string(HOIDINI_CLI) + " synthesize --out " + root +
                                        "/set --per-pair 1 --objects mug --actions lift,drink --test 0.9 --val 0");
  // Exit 3: a gate of so small a set may fail (the drink's penetration); the set is written.
  ASSERT_TRUE(syn.code == 0 || syn.code == 3) << syn.out;
  // A second set with a held-out object: its sequence gets a table of its own.
  const CommandResult held = run_command(std::string(HOIDINI_CLI) + " synthesize --out " + root +
                                         "/held --per-pair 1 --objects tall_mug --actions lift");
  ASSERT_TRUE(held.code == 0 || held.code == 3) << held.out;
  const CommandResult r = run_command(
      std::string(HOIDINI_CLI) + " eval --data " + root + "/set," + root + "/held --out " + root +
      "/out --sequences 3 --seeds 2 --modes inference_only,hoidini --dno-steps 2,2 --grasp-refine 2");
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("| data |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| hoidini |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| contact (mm) | anchor-surface (mm) |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("| interaction | adherent | plausible | ≤ 5 mm |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Held-out objects (1 of 3 sequences)"), std::string::npos) << r.out;
  EXPECT_EQ(read_all(root + "/out/eval.md"), r.out.substr(r.out.find("| |"), read_all(root + "/out/eval.md").size()));
  const json j = read_json(root + "/out/eval.json");
  EXPECT_EQ(j["sequences"], 3);
  EXPECT_EQ(j["held_out_sequences"], 1);
  EXPECT_EQ(j["modes"], json({"inference_only", "hoidini"}));
  EXPECT_EQ(j["dno"]["contactRefit"], nullptr) << "the profile's";
  EXPECT_EQ(j["dno"]["graspRefine"], 2);
  ASSERT_EQ(j["per_sequence"].size(), 3u);
  int held_out = 0;
  for (const json& s : j["per_sequence"])
    if (s["held_out"].get<bool>()) {
      EXPECT_EQ(s["object"], "tall_mug");
      ++held_out;
    }
  EXPECT_EQ(held_out, 1);
  EXPECT_EQ(j["summary_held_out"]["data"]["floating_mm"]["n"], 1);
  EXPECT_EQ(j["summary_held_out"]["hoidini"]["interaction"]["n"], 2) << "one sequence x two seeds";
  EXPECT_EQ(j["per_sequence"][0]["outputs"].size(), 4u) << "2 seeds x 2 modes";
  EXPECT_EQ(j["summary"]["data"]["floating_mm"]["n"], 3) << "one per sequence";
  EXPECT_EQ(j["summary"]["data"]["interaction"]["ok"], 3) << "the data touches and moves its objects";
  for (const char* row : {"inference_only", "hoidini"}) {
    const json& r = j["summary"][row];
    EXPECT_EQ(r["interaction"]["n"], 6) << row << ": sequences x seeds";
    // The contact figures count only the outputs with an interaction (at 2 DNO steps the embedded
    // model's hand may not reach the object it moves); the others count every output.
    EXPECT_EQ(r["floating_mm"]["n"], r["interaction"]["ok"]) << row;
    EXPECT_EQ(r["jitter"]["n"], 6) << row;
  }
  EXPECT_EQ(j["summary"]["hoidini"]["diversity_m"]["n"], 3);
  EXPECT_EQ(j["summary"]["hoidini"]["checks"]["drink"]["n"], 2) << "the drink sequence, both seeds";
  EXPECT_EQ(j["summary"]["hoidini"]["checks"]["interaction"]["n"], 6) << "every output";
  EXPECT_EQ(j["summary"]["hoidini"]["adherent"]["n"], 6);
  EXPECT_EQ(j["summary"]["data"]["checks"]["lift"]["n"], 2) << "the two lift sequences' data";
  EXPECT_EQ(j["summary"]["data"]["checks"]["lift"]["ok"], 2) << "the data lifts its objects";
  for (const json& s : j["per_sequence"])
    for (const json& o : s["outputs"]) {
      const json& m = o["metrics"];
      EXPECT_TRUE(m["plausibility"].contains("max_foot_glide_cm"));
      if (!m["interaction"].get<bool>()) {
        EXPECT_TRUE(m["contact_distance_mm"].is_null()) << "absent, not 0";
      }
    }
  EXPECT_NE(r.out.find("Prompt checks (outputs that pass / outputs checked):"), std::string::npos) << r.out;

  const auto refused = [&](const std::string& args, const std::string& message) {
    SCOPED_TRACE(args);
    const CommandResult e = run_command(std::string(HOIDINI_CLI) + " eval " + args + " 2>&1");
    EXPECT_NE(e.code, 0);
    EXPECT_NE(e.out.find(message), std::string::npos) << e.out;
    EXPECT_EQ(std::count(e.out.begin(), e.out.end(), '\n'), 1) << e.out;
  };
  const std::string io = "--data " + root + "/set --out " + root + "/bad";
  refused(io + " --modes hoidini,fast", "--modes must be one of hoidini, inference_only, phase2_only, single_phase, nn_contacts, classifier_guidance, got 'fast'");
  refused(io + " --modes hoidini,hoidini", "listed twice");
  refused(io + " --dno-steps 0,1", "--dno-steps P1 must be in [1, 5000], got 0");
  refused(io + " --contact-refit x", "--contact-refit must be an integer");
  refused(io + " --grasp-refine -1", "--grasp-refine must be in [0, 5000], got -1");
  refused(io + " --frames -5", "--frames must be in [1, 4000], got -5");
  refused(io + " --frames 10", "--frames leaves no frame to generate after the model's 15-frame start (use at least 16), got 10");
  refused(io + " --split val", "no sequence in split 'val'");
  refused("--data /nonexistent --out " + root + "/bad", "/nonexistent");
  refused("--out " + root + "/bad", "--data DIR or --prompts FILE (one of them) and --out DIR are required");
  refused("--data " + root + "/set,,x --out " + root + "/bad", "--data: an empty directory name");
  EXPECT_TRUE(files_in(root + "/bad").empty());
}

// `hoidini eval --prompts` on the prompt set's smoke subset (few DNO steps: the run, the files, the
// tables and the resumption, not the quality): every job saved with its prompt checks, a rerun runs
// nothing, a broken prompt set is one line.
TEST(DnoModes, EvalOfThePromptSetSavesEveryJobAndResumes) {
  const std::string out = fresh_dir("dno_modes", "prompts") + "/out";
  const std::string cmd = std::string(HOIDINI_CLI) + " eval --prompts " + source_dir() +
                          "/tests/data/prompt_set.json --subset smoke --modes hoidini --dno-steps 10,10 "
                          "--grasp-refine 10 --threads 2 --seeds 1 --out " + out;
  const CommandResult r = run_command(cmd);
  ASSERT_EQ(r.code, 0) << r.out;
  EXPECT_NE(r.out.find("| interaction | adherent | plausible | ≤ 5 mm |"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("Adherent jobs by action"), std::string::npos) << r.out;
  EXPECT_EQ(files_in(out + "/jobs"), (std::vector<std::string>{"drink-can-01__hoidini__s0__t2.json",
                                                                "lift-mug-01__hoidini__s0__t2.json",
                                                                "place-box-01__hoidini__s0__t2.json"}));
  const json job = read_json(out + "/jobs/drink-can-01__hoidini__s0__t2.json");
  EXPECT_EQ(job["prompt"], "sip the soda");
  std::vector<std::string> names;
  for (const json& c : job["metrics"]["prompt_checks"]["checks"]) names.push_back(c["name"]);
  EXPECT_EQ(names, (std::vector<std::string>{"interaction", "drink", "hand"})) << "its labels' checks";
  const json summary = read_json(out + "/prompts.json");
  EXPECT_EQ(summary["jobs"], 3);
  EXPECT_EQ(summary["summary"]["hoidini"]["interaction"]["n"], 3);
  EXPECT_EQ(summary["summary"]["hoidini"]["adherent_by_action"]["drink"]["n"], 1);
  // A rerun finds every job done and rebuilds the same tables.
  const CommandResult again = run_command(cmd);
  ASSERT_EQ(again.code, 0) << again.out;
  EXPECT_NE(again.out.find("3 of 3 jobs already done"), std::string::npos) << again.out;
  EXPECT_EQ(read_json(out + "/prompts.json")["summary"], summary["summary"]);
  // Refused in one line: a broken prompt set, an unknown subset or prompt id, --subset without --prompts.
  const std::string broken = fresh_dir("dno_modes", "prompts") + "/broken.json";
  std::ofstream(broken) << R"({"format": "hoidini-prompt-set", "prompts": [{"id": "x-mug-01", "prompt": "p",
      "object": "mug", "steps": [{"action": "juggle"}], "hand": "either", "end": "held"}]})";
  for (const auto& [args, message] : std::vector<std::pair<std::string, std::string>>{
           {"--prompts " + broken + " --out " + out, "x-mug-01: unknown action"},
           {"--prompts " + broken + " --subset nope --out " + out, "unknown action"},
           {"--prompts " + std::string(HOIDINI_SOURCE_DIR) + "/tests/data/prompt_set.json --subset lift-mug-01,nope --out " + out,
            "the prompt set has no subset or prompt 'nope'"},
           {"--data " + out + " --subset smoke --out " + out, "--subset goes with --prompts"}}) {
    const CommandResult e = run_command(std::string(HOIDINI_CLI) + " eval " + args);
    EXPECT_NE(e.code, 0) << args;
    EXPECT_NE(e.out.find(message), std::string::npos) << args << ": " << e.out;
    EXPECT_EQ(std::count(e.out.begin(), e.out.end(), '\n'), 1) << e.out;
  }
}

}  // namespace
}  // namespace hoidini::test
