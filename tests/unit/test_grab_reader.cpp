// The GRAB reader against its numpy twin (tests/reference/twin_grab.py): a random sequence in GRAB's
// pickled layout, flattened by the shipped scripts/grab_flatten.py, must read as the twin computes
// it the reference's way (spec 12.2-12.4): the 120 -> 20 fps stride, the proximity cut with its last
// valid frame kept, SMPL-X's pose in our frame, contacts per anchor, local points, the table. Broken
// files must be refused with the field named.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "body/rotations.h"
#include "data/grab_reader.h"
#include "support/errors.h"
#include "support/grab_fixture.h"
#include "support/twin.h"

namespace hoidini::test {
namespace {

struct Read {
  data::Sequence seq;
  data::GrabSequenceInfo info;
};

Read read_case(const GrabCase& c, const data::GrabPrompts& prompts = {}) {
  const data::GrabBody body = data::load_grab_body(c.smplx(), {.hand_faces = 0});
  data::GrabMeshes meshes(c.mesh_dir(), 4000);
  Read r;
  r.seq = data::read_grab_sequence(c.flat(), c.id, body, meshes, prompts, {}, &r.info);
  return r;
}

double max_diff(const std::vector<float>& a, const std::vector<double>& b) {
  EXPECT_EQ(a.size(), b.size());
  double m = 0;
  for (size_t i = 0; i < std::min(a.size(), b.size()); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

TEST(GrabReader, MatchesTheTwin) {
  const GrabCase c = make_grab_case("match", "mug", "drink");
  const Read r = read_case(c);
  const data::Sequence& s = r.seq;
  const auto& e = c.expected;

  // Stride 6 and the cut, inclusive at both ends, on the 20 fps frames.
  const std::vector<int64_t> cut = e.values<int64_t>("cut");
  EXPECT_EQ(r.info.source_frames, e.values<int64_t>("source_frames")[0]);
  EXPECT_EQ(r.info.stride, 6);
  EXPECT_EQ(r.info.cut_first, cut[0]);
  EXPECT_EQ(r.info.cut_last, cut[1]);
  EXPECT_EQ(s.frames(), cut[1] - cut[0] + 1);
  EXPECT_GT(cut[0], 0);  // the case walks in and out: the cut really cuts
  EXPECT_LT(cut[1], (r.info.source_frames + 5) / 6 - 1);

  // The body: SMPL-X's rotations in our frame, pelvis position, joints by our FK and LBS data.
  const std::vector<double> rot = e.values<double>("rot");
  std::vector<double> aa(s.pose.begin(), s.pose.end()), ours(rot.size());
  body::axis_angle_to_matrix<double>(nn::View<double>(ours.data(), {s.frames() * body::kJoints, 3, 3}),
                                     nn::CView<double>(aa.data(), {s.frames() * body::kJoints, 3}));
  double m = 0;
  for (size_t i = 0; i < rot.size(); ++i) m = std::max(m, std::abs(ours[i] - rot[i]));
  EXPECT_LT(m, 1e-5) << "local rotations";
  EXPECT_LT(max_diff(s.trans, e.values<double>("trans")), 1e-5) << "pelvis";
  EXPECT_LT(max_diff(s.joints, e.values<double>("joints")), 1e-5) << "joints";

  // The object in the column convention, the table posed at frame 0.
  EXPECT_LT(max_diff(s.object_rot, e.values<double>("object_rot")), 1e-6);
  EXPECT_LT(max_diff(s.object_trans, e.values<double>("object_trans")), 1e-6);
  const std::vector<double> table = e.values<double>("table");
  EXPECT_LT(max_diff(std::vector<float>(s.table.begin(), s.table.end()), table), 1e-5);
  EXPECT_FALSE(r.info.table_fallback);

  // Contacts per anchor, exactly; some on and some off in each hand.
  const std::vector<double> contacts = e.values<double>("contacts");
  EXPECT_EQ(max_diff(s.contacts, contacts), 0.0);
  double left = 0, right = 0;
  for (int64_t t = 0; t < s.frames(); ++t)
    for (int a = 0; a < body::kAnchors; ++a)
      (a < body::kAnchorsPerHand ? left : right) += contacts[t * 60 + a];
  EXPECT_GT(left, 0);
  EXPECT_GT(right, left);
  EXPECT_LT(left + right, 0.5 * s.frames() * 60);
  EXPECT_EQ(s.hand, "both");

  // Local points: rest-frame object vertices nearest to the posed anchors. Where a near-tie picks
  // another vertex, it must be as near as the twin's.
  const std::vector<double> lp = e.values<double>("local_points"), aw = e.values<double>("anchor_world"),
                            rt = e.values<double>("object_trans"), rr = e.values<double>("object_rot");
  int64_t differ = 0;
  for (int64_t i = 0; i < s.frames() * body::kAnchors; ++i) {
    const int64_t t = i / body::kAnchors;
    auto dist = [&](auto p) {  // |R p + t - anchor|
      double d2 = 0;
      for (int r = 0; r < 3; ++r) {
        double w = rt[t * 3 + r];
        for (int k = 0; k < 3; ++k) w += rr[t * 9 + r * 3 + k] * p[k];
        d2 += (w - aw[i * 3 + r]) * (w - aw[i * 3 + r]);
      }
      return std::sqrt(d2);
    };
    const double ours_d = dist(&s.local_points[i * 3]), twin_d = dist(&lp[i * 3]);
    if (std::abs(s.local_points[i * 3] - lp[i * 3]) > 1e-7) ++differ;
    EXPECT_NEAR(ours_d, twin_d, 1e-6) << "anchor " << i % body::kAnchors << " frame " << t;
  }
  EXPECT_LT(differ, s.frames());

  // Metadata: the templated prompt, the intent, the mesh file.
  EXPECT_EQ(s.prompt, "The person is drinking from a mug.");
  EXPECT_EQ(s.action, "drink");
  EXPECT_EQ(s.body, "smplx");
  EXPECT_EQ(std::filesystem::path(s.object).filename(), "mug.ply");
  EXPECT_EQ(data::read_grab_intent(c.flat()), "drink");
}

TEST(GrabReader, ClockwiseTableUsesTheFallbackIdsAndCsvPrompts) {
  const GrabCase c =
      make_grab_case("clockwise", "cubemedium", "pass", {"--clockwise-table", "--binary-table"});
  const Read r = read_case(c, data::GrabPrompts::read_csv(c.dir + "/prompts.csv"));
  EXPECT_TRUE(r.info.table_fallback);
  const std::vector<double> table = c.expected.values<double>("table");
  EXPECT_LT(max_diff(std::vector<float>(r.seq.table.begin(), r.seq.table.end()), table), 1e-5);
  EXPECT_EQ(r.seq.prompt, "The person, in a prompt with a comma, holds a \"cubemedium\".");
  EXPECT_EQ(data::grab_template_prompt("pass", "cubemedium"), "The person is passing a medium cube.");
  EXPECT_EQ(data::grab_template_prompt("staple", "stapler"), "The person is stapling with a stapler.");
  EXPECT_EQ(data::grab_template_prompt("eat", "apple"), "The person is eating an apple.");
}

TEST(GrabReader, ProximityCutKeepsTheLastValidFrame) {
  // limit = 0.85 * 10 + 0.15 * 0 = 8.5: frames 1..4 qualify, frame 4 included (spec 16.10 fixed).
  EXPECT_EQ(data::proximity_cut({9, 8, 0, 5, 8.4, 10}, 0.85), (std::pair<int64_t, int64_t>{1, 4}));
  EXPECT_EQ(data::proximity_cut({2, 2, 2}, 0.85), (std::pair<int64_t, int64_t>{0, 2}));
}

TEST(GrabReader, BrokenFilesNameTheField) {
  const GrabCase c = make_grab_case("broken", "mug", "drink", {"--frames", "60"});
  const std::string dir = c.dir + "/broken";
  const CommandResult made = run_python(twin_command("broken " + c.flat() + " " + dir));
  ASSERT_EQ(made.code, 0) << made.out;
  const data::GrabBody body = data::load_grab_body(c.smplx(), {.hand_faces = 0});
  data::GrabMeshes meshes(c.mesh_dir(), 4000);
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"missing_transl", {"missing keys: body.params.transl"}},
      {"missing_contact", {"missing keys: contact.body"}},
      {"body_pose_shape", {"'body.params.body_pose' has shape (60, 60); expected (60, 63)"}},
      {"hand_frames", {"'lhand.params.fullpose' has shape (59, 45)"}},
      {"contact_vertices", {"'contact.body' has shape", "vertices of"}},
      {"framerate_25", {"framerate 25 is not a whole multiple of 20"}},
      {"n_frames", {"n_frames is 61"}},
      {"nan_pose", {"'body.params.body_pose' has a non-finite value"}},
      {"intent_float", {"'motion_intent'", "expected a string"}},
      {"unknown_object", {"GRAB object 'teapot'", "teapot.ply"}},
      {"version_2", {"flatten_version 2"}},
      {"not_flattened", {"no 'flatten_version'"}},
  };
  for (const auto& [name, parts] : cases) {
    const std::string path = dir + "/" + name + ".npz";
    const std::string err = error_of([&] { data::read_grab_sequence(path, "x", body, meshes, {}); });
    EXPECT_TRUE(contains(err, path)) << name << ": " << err;
    for (const auto& p : parts) EXPECT_TRUE(contains(err, p)) << name << ": " << err;
  }
  EXPECT_TRUE(contains(error_of([&] { data::read_grab_sequence(c.raw, "x", body, meshes, {}); }),
                       "an unflattened GRAB file"));
  EXPECT_TRUE(contains(error_of([&] { data::read_grab_sequence(dir + "/none.npz", "x", body, meshes, {}); }),
                       "none.npz: no such file"));
  data::GrabMeshes no_meshes(c.dir + "/nowhere", 4000);
  EXPECT_TRUE(contains(error_of([&] { data::read_grab_sequence(c.flat(), "x", body, no_meshes, {}); }),
                       "nowhere/mug.ply"));
}

TEST(GrabFlatten, RefusesPicklesThatRunCode) {
  const std::string dir = work_dir("grab_evil");
  std::filesystem::remove(dir + "/pwned");
  ASSERT_EQ(run_python(twin_command("evil " + dir)).code, 0);
  const CommandResult r = run_python(flatten_command(dir + "/raw", dir + "/flat"));
  EXPECT_EQ(r.code, 1) << r.out;
  EXPECT_TRUE(contains(r.out, "refusing to load posix.system")) << r.out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/pwned"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/flat/s1/evil.npz"));
}

}  // namespace
}  // namespace hoidini::test
