// api::prompt_goals: the object goals a prompt's reading gives, in the canonical scene with the
// built-in body and the library's mug: where each goal puts the object and at which frames.
#include <gtest/gtest.h>

#include <cmath>

#include "body/face.h"
#include "body/pose.h"
#include "body/skeleton.h"
#include "geometry/mesh_io.h"
#include "nn/model_file.h"
#include "nn/prompt_reading.h"
#include "prompt_goals.h"
#include "support/assets.h"

namespace hoidini::test {
namespace {

using geometry::Vec3d;
using geometry::operator+;
using geometry::operator*;

const geometry::Mesh& mug() {
  static const geometry::Mesh m = geometry::load_mesh(library_mesh_file("mug")).mesh;
  return m;
}

nn::PromptReading read(const std::string& prompt) {
  static const nn::WordTokenizer v(nn::read_model(embedded_model_file()).config.compact_text.vocab);
  return nn::read_prompt(prompt, v);
}

// The canonical scene, turned about z by yaw with the person.
diffusion::SceneSpec scene(double yaw = 0) {
  diffusion::SceneSpec s;
  s.start.yaw = yaw;
  const Vec3d c = geometry::Table::kCanonicalCentre;
  s.table = geometry::Table::rectangle({c[0] * std::cos(yaw) - c[1] * std::sin(yaw), c[0] * std::sin(yaw) + c[1] * std::cos(yaw), c[2]},
                                       geometry::Table::kCanonicalSizeX, geometry::Table::kCanonicalSizeY, yaw);
  s.object = diffusion::default_object_pose(mug(), s.table, s.start);
  return s;
}

api::PromptGoals goals(const std::string& prompt, const diffusion::SceneSpec& s = scene(), int64_t frames = 115) {
  return api::prompt_goals(read(prompt), s, mug(), builtin_body(), frames);
}

Vec3d translation(const dno::GoalTarget& g) { return g.translation; }

// The mouth point of the built-in body standing at the scene's start.
Vec3d standing_mouth(const diffusion::SceneSpec& s) {
  const body::WorldPose w = body::world_pose(builtin_body(), diffusion::standing_pose(builtin_body(), s.start));
  std::vector<float> joints(w.joints.begin(), w.joints.end()), rot(w.global.begin(), w.global.end());
  return body::posed_on_joint(builtin_body(), body::kHead, body::rest_mouth_point(builtin_body()), joints.data(),
                              rot.data());
}
double distance(const Vec3d& a, const Vec3d& b) { return std::hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]); }

TEST(PromptGoals, AMoveEndsTheNamedWayAndRestsThere) {
  const diffusion::SceneSpec s = scene();
  const Vec3d t0 = s.object->translation;
  const api::PromptGoals g = goals("move the mug 15 cm to the left");
  ASSERT_EQ(g.goals.size(), 3u);
  EXPECT_EQ(g.goals[0].frame, 114 - 14);
  EXPECT_EQ(g.goals[1].frame, 114 - 7);
  EXPECT_EQ(g.goals[2].frame, 114);
  EXPECT_EQ(g.release_from, 115 - 8) << "the hands let go over the last 8 frames";
  for (const dno::GoalTarget& t : g.goals) {
    EXPECT_FALSE(t.rotation.has_value()) << "location only";
    EXPECT_NEAR(distance(translation(t), {t0[0] - 0.15, t0[1], t0[2]}), 0, 1e-9) << "the person's left is -x at yaw 0";
  }
  ASSERT_EQ(g.said.size(), 1u);
  EXPECT_NE(g.said[0].find("left"), std::string::npos) << g.said[0];
  // Turned with the person: at a heading of 90° (facing -x) the left is -y.
  const diffusion::SceneSpec turned = scene(M_PI / 2);
  const Vec3d u0 = turned.object->translation, u = translation(goals("move the mug 15 cm to the left", turned).goals[2]);
  EXPECT_NEAR(u[0] - u0[0], 0, 1e-9);
  EXPECT_NEAR(u[1] - u0[1], -0.15, 1e-9);
}

TEST(PromptGoals, AMoveTooFarIsShortenedToTheTableAndTheReach) {
  const diffusion::SceneSpec s = scene();
  const Vec3d t0 = s.object->translation;
  const Vec3d t = translation(goals("push the mug 80 cm away").goals.back());
  EXPECT_NEAR(t[0], t0[0], 1e-9);
  EXPECT_GT(t[1] - t0[1], 0.06 - 1e-9);
  EXPECT_LT(t[1] - t0[1], 0.8);
  const Vec3d pelvis = body::world_pose(builtin_body(), diffusion::standing_pose(builtin_body(), s.start)).joint(0);
  EXPECT_LE(std::hypot(t[0] - pelvis[0], t[1] - pelvis[1]), 0.7 + 1e-9);
  body::ObjectPose p = *s.object;
  p.translation = t;
  for (int64_t v = 0; v < mug().num_vertices(); ++v)
    EXPECT_GE(s.table.edge_distance(p.to_world(geometry::to_d(mug().vertex(v)))), 0.01 - 1e-9) << "on the table";
}

TEST(PromptGoals, SettingItDownElsewhereHasOnlyTheMovesEnd) {
  const Vec3d t0 = scene().object->translation;
  const api::PromptGoals g = goals("set the mug down 15 cm to the right");
  ASSERT_EQ(g.goals.size(), 3u);
  for (const dno::GoalTarget& t : g.goals) EXPECT_NEAR(t.translation[0] - t0[0], 0.15, 1e-9);
}

TEST(PromptGoals, MovingItAndPuttingItBackEndsAtTheStart) {
  const Vec3d t0 = scene().object->translation;
  const api::PromptGoals g = goals("move the mug to the right, then put it back");
  ASSERT_EQ(g.goals.size(), 6u) << "three at the spot mid-way, three at the start at the end";
  for (size_t k = 0; k < 3; ++k) {
    EXPECT_GT(translation(g.goals[k])[0] - t0[0], 0.05) << "the move, at rest mid-way";
    EXPECT_NEAR(distance(translation(g.goals[k]), translation(g.goals[0])), 0, 1e-12);
    EXPECT_LT(g.goals[k].frame, g.goals[k + 1].frame);
  }
  EXPECT_GE(g.goals[2].frame - g.goals[0].frame, 10) << "half a second at rest there";
  EXPECT_EQ(g.rest_between, (std::array<int64_t, 2>{g.goals[0].frame, g.goals[2].frame + 1}));
  EXPECT_EQ(goals("move the mug to the right").rest_between, (std::array<int64_t, 2>{-1, -1}));
  EXPECT_NEAR(distance(translation(g.goals[5]), t0), 0, 1e-12);
  EXPECT_EQ(g.goals[5].frame, 114);
}

TEST(PromptGoals, ADrinkBringsTheRimToTheMouthTiltedTowardTheFace) {
  const diffusion::SceneSpec s = scene();
  const api::PromptGoals g = goals("have a sip from the mug");
  ASSERT_EQ(g.goals.size(), 2u);
  const Vec3d mouth = standing_mouth(s);
  const geometry::Bounds b = geometry::bounds(mug());
  for (const dno::GoalTarget& t : g.goals) {
    ASSERT_TRUE(t.rotation.has_value());
    body::ObjectPose p{*t.rotation, t.translation};
    // The mug's nearest top vertex (its near rim) is at the mouth, within the rim's thickness.
    double nearest = 1e9;
    for (int64_t v = 0; v < mug().num_vertices(); ++v)
      if (mug().vertex(v)[2] > b.hi[2] - 0.005) nearest = std::min(nearest, distance(p.to_world(geometry::to_d(mug().vertex(v))), mouth));
    EXPECT_NEAR(nearest, 0.01, 1e-6) << "1 cm in front of the lips";
    const Vec3d up = body::mat_vec(*t.rotation, {0, 0, 1});
    EXPECT_LT(up[1], -0.3) << "the top leans toward the person (-y)";
    // The mouth goal's place is where the goals put the mouth.
    EXPECT_NEAR(distance(p.to_world(g.mouth.place), mouth), 0, 1e-6);
  }
  // Phases 2 and 3 hold the mouth at the rim between the two goals.
  EXPECT_EQ(g.mouth.first, g.goals[0].frame);
  EXPECT_EQ(g.mouth.last, g.goals[1].frame);
  EXPECT_FALSE(goals("lift the mug").mouth.active());
}

TEST(PromptGoals, APourTipsTowardTheMidlineAndAShakeSwings) {
  const api::PromptGoals pour = goals("pour out the mug");
  ASSERT_EQ(pour.goals.size(), 2u);
  const Vec3d up = body::mat_vec(*pour.goals[0].rotation, {0, 0, 1});
  EXPECT_NEAR(std::acos(up[2]) * 180 / M_PI, 85, 1e-6);
  EXPECT_LT(up[0], 0) << "the mug starts on the right: it tips toward -x";
  const api::PromptGoals shake = goals("shake the mug");
  ASSERT_EQ(shake.goals.size(), 6u);
  for (size_t k = 1; k < shake.goals.size(); ++k) {
    EXPECT_EQ(shake.goals[k].frame - shake.goals[k - 1].frame, 3);
    const double dx = shake.goals[k].translation[0] - shake.goals[k - 1].translation[0];
    EXPECT_NEAR(std::abs(dx), 0.1, 1e-9);
    EXPECT_EQ(dx > 0, k % 2 == 0) << "alternate sides";
  }
}

TEST(PromptGoals, ALookHoldsItUpBeforeTheEyes) {
  const diffusion::SceneSpec s = scene();
  const api::PromptGoals g = goals("have a close look at the mug");
  ASSERT_EQ(g.goals.size(), 2u);
  const Vec3d mouth = standing_mouth(s);
  const geometry::Bounds b = geometry::bounds(mug());
  for (const dno::GoalTarget& t : g.goals) {
    EXPECT_FALSE(t.rotation.has_value()) << "location only";
    body::ObjectPose p{s.object->rotation, t.translation};
    const Vec3d c = p.to_world(b.center());
    EXPECT_NEAR(c[1] - mouth[1], 0.3, 1e-6) << "30 cm in front of the face (+y)";
    EXPECT_NEAR(c[0] - mouth[0], 0.05, 1e-6) << "on the side of the hand nearer the mug (the right)";
    EXPECT_NEAR(c[2] - mouth[2], 0.02, 1e-6);
  }
  EXPECT_LT(g.goals[0].frame, g.goals[1].frame);
  EXPECT_EQ(g.release_from, -1);
}

// A pass is handed over before the chest on the midline around its frame, where the second hand
// takes it; both hands, or a carry, ask for the second hand without a goal; the right axis turns
// with the person; a named hand asks that hand to hold.
TEST(PromptGoals, APassIsHandedOverBeforeTheChestAndBothHandsHold) {
  const double yaw = 0.5;
  const diffusion::SceneSpec s = scene(yaw);
  const api::PromptGoals g = goals("switch the mug to the other hand", s);
  ASSERT_EQ(g.goals.size(), 2u);
  EXPECT_EQ(g.second_hand.hands, dno::Hands::Pass);
  EXPECT_EQ(g.goals[0].frame, g.second_hand.pass_at - dno::kPassOverlap);
  EXPECT_EQ(g.goals[1].frame, g.second_hand.pass_at + dno::kPassOverlap);
  EXPECT_EQ(g.second_hand.pass_at, api::kStillFrames + 43) << "half-way through the action's frames";
  EXPECT_EQ(g.second_hand.named, -1) << "no hand named: the plan's";
  EXPECT_EQ(goals("pass the mug from your left hand to your right").second_hand.named, 0);
  const Vec3d right{std::cos(yaw), std::sin(yaw), 0}, forward{-std::sin(yaw), std::cos(yaw), 0};
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(g.second_hand.right[k], right[k], 1e-6);
  const body::WorldPose w = body::world_pose(builtin_body(), diffusion::standing_pose(builtin_body(), s.start));
  const Vec3d pelvis = w.joint(0), mouth = standing_mouth(s);
  for (const dno::GoalTarget& t : g.goals) {
    EXPECT_FALSE(t.rotation.has_value()) << "location only";
    const Vec3d c = body::ObjectPose{s.object->rotation, t.translation}.to_world(geometry::bounds(mug()).center());
    const Vec3d d{c[0] - pelvis[0], c[1] - pelvis[1], c[2] - mouth[2]};
    EXPECT_NEAR(geometry::dot(d, forward), 0.35, 1e-6) << "ahead of the pelvis";
    EXPECT_NEAR(geometry::dot(d, right), 0, 1e-6) << "on the midline";
    EXPECT_NEAR(d[2], -0.35, 1e-6) << "below the mouth";
  }
  for (const char* both : {"lift the mug with both hands", "carry the mug across the table"})
    EXPECT_EQ(goals(both).second_hand.hands, dno::Hands::Both) << both;
  const api::PromptGoals left = goals("lift the mug with the left hand");
  EXPECT_EQ(left.second_hand.hands, dno::Hands::Named);
  EXPECT_EQ(left.second_hand.named, 0);
  EXPECT_EQ(goals("raise the mug, right hand").second_hand.named, 1);
  EXPECT_EQ(goals("lift the mug").second_hand.hands, dno::Hands::AsPlanned) << "no hand named";
}

// A lift asked for alone goes straight up, as high as the words say; a step that raises it (a
// drink) leaves the goals to it.
TEST(PromptGoals, ALiftAloneRisesStraightUp) {
  const diffusion::SceneSpec s = scene();
  for (const auto& [prompt, rise] : std::vector<std::pair<const char*, double>>{{"lift the cup", 0.2},
                                                                                {"raise the cup a little", 0.1},
                                                                                {"lift the mug up high", 0.35},
                                                                                {"raise the cup by 12 cm", 0.12},
                                                                                {"lift the mug 2 m", 0.45}}) {
    const api::PromptGoals g = goals(prompt);
    ASSERT_EQ(g.goals.size(), 2u) << prompt;
    for (const dno::GoalTarget& t : g.goals) {
      EXPECT_FALSE(t.rotation.has_value());
      for (int k = 0; k < 3; ++k)
        EXPECT_NEAR(t.translation[k] - s.object->translation[k], k == 2 ? rise : 0, 1e-9) << prompt;
    }
    EXPECT_LT(g.goals[0].frame, g.goals[1].frame);
  }
  EXPECT_EQ(goals("pick up the mug and drink from it").goals.size(), 2u) << "the drink's goals alone";
}

// A lift that then puts the object somewhere raises it on the way there, before the end's rest
// goals: up at the asked height on the line from the start spot to the end spot.
TEST(PromptGoals, ALiftThenPutCarriesItRaised) {
  const diffusion::SceneSpec s = scene();
  const Vec3d t0 = s.object->translation;
  for (const auto& [prompt, rise] : std::vector<std::pair<const char*, double>>{
           {"lift the mug and put it down", 0.2},
           {"pick up the mug, raise it up high, then put it back", 0.35},
           {"pick up the mug and set it down 15 cm to the left", 0.2}}) {
    const api::PromptGoals g = goals(prompt);
    ASSERT_EQ(g.goals.size(), 5u) << prompt << ": three rest goals and two raised";
    const dno::GoalTarget& rest = g.goals.front();
    for (size_t k = 3; k < 5; ++k) {
      const dno::GoalTarget& up = g.goals[k];
      EXPECT_LT(up.frame, rest.frame) << prompt;
      EXPECT_GT(up.frame, api::kStillFrames) << prompt;
      const double along = double(up.frame - api::kStillFrames) / double(rest.frame - api::kStillFrames);
      for (int c = 0; c < 3; ++c)
        EXPECT_NEAR(up.translation[c], t0[c] + along * (rest.translation[c] - t0[c]) + (c == 2 ? rise : 0),
                    1e-9)
            << prompt;
    }
    EXPECT_LT(g.goals[3].frame, g.goals[4].frame);
  }
  EXPECT_EQ(goals("lift the mug and put it down", s, 40).goals.size(), 3u)
      << "no time to raise it: the rest alone";
  EXPECT_EQ(goals("move the mug to the left").goals.size(), 3u) << "a move without a lift slides";
  // Moved and back: raised half way out to the spot and half way home, between the two rests.
  const api::PromptGoals b = goals("pick up the mug, move it to the left and then put it back");
  ASSERT_EQ(b.goals.size(), 8u) << "three at the spot, three at the start, two raised";
  const Vec3d spot = translation(b.goals[0]), half = 0.5 * (spot + t0);
  EXPECT_LT(b.goals[6].frame, b.goals[0].frame);
  EXPECT_GT(b.goals[7].frame, b.goals[2].frame);
  EXPECT_LT(b.goals[7].frame, b.goals[3].frame);
  for (size_t k = 6; k < 8; ++k)
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(b.goals[k].translation[c], half[c] + (c == 2 ? 0.2 : 0), 1e-9);
  EXPECT_EQ(goals("pick up the mug, move it to the left and then put it back", s, 70).goals.size(), 7u)
      << "no time between the rests to raise it on the way home: raised on the way out alone";
}

// Kept in hand at the end: the last frame's goal holds it above its start, as high as a lift would.
TEST(PromptGoals, KeepHoldingItEndsAboveTheStart) {
  const diffusion::SceneSpec s = scene();
  for (const auto& [prompt, rise] :
       std::vector<std::pair<const char*, double>>{{"give the mug a shake and keep holding it", 0.2},
                                                   {"raise the mug a little and keep holding it", 0.1}}) {
    const api::PromptGoals g = goals(prompt);
    ASSERT_FALSE(g.goals.empty()) << prompt;
    const dno::GoalTarget& last = g.goals.back();
    EXPECT_EQ(last.frame, 114) << prompt;
    EXPECT_FALSE(last.rotation.has_value());
    for (int c = 0; c < 3; ++c)
      EXPECT_NEAR(last.translation[c] - s.object->translation[c], c == 2 ? rise : 0, 1e-9) << prompt;
    EXPECT_EQ(g.release_from, -1) << prompt;
  }
  EXPECT_EQ(goals("move the mug to the left and keep holding it").goals.size(), 3u)
      << "moved: its own end goals";
}

TEST(PromptGoals, NoGoalsInAWindowTooShortAndNoReleaseWhenHeld) {
  EXPECT_TRUE(goals("move the mug to the left", scene(), 30).goals.empty());
  EXPECT_EQ(goals("lift the mug and put it down").goals.size(), 5u);
  EXPECT_EQ(goals("lift the mug").release_from, -1) << "held at the end: no release";
  EXPECT_TRUE(goals("lift the mug", scene(), 30).goals.empty());
}

}  // namespace
}  // namespace hoidini::test
