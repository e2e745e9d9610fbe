// The quality checks (core/eval/plausibility.h, prompt_checks.h, body/face.h) on hand-made motions of
// the built-in body: each check passes on a motion that does the thing and fails on one that stops
// short (a drink that reaches the mouth and one that does not, a glide and a step, ...).
#include <gtest/gtest.h>

#include <cmath>

#include "body/face.h"
#include "body/skeleton.h"
#include "eval/plausibility.h"
#include "eval/prompt_checks.h"
#include "support/assets.h"
#include "support/meshes.h"

namespace hoidini::test {
namespace {

using eval::StepKind;
constexpr int64_t J = body::kJoints;

// A 6 x 6 x 12 cm box, its base at z = 0 (a mesh file's convention).
const geometry::Scene& box() {
  static const geometry::Scene s = [] {
    geometry::Mesh m = box_mesh({0.03f, 0.03f, 0.06f});
    for (size_t i = 2; i < m.vertices.size(); i += 3) m.vertices[i] += 0.06f;
    return geometry::Scene(m);
  }();
  return s;
}

// F frames of the built-in body standing at the origin facing +y, the box resting on the canonical
// table at (0.17, 0.5), no contact; each test moves what it needs.
struct Scenario {
  const body::BodyModel& body = builtin_body();
  int64_t F;
  std::vector<float> joints, rot, vertices, orot, otrans;
  std::vector<eval::FrameMetrics> frames;
  geometry::Table table = geometry::Table::canonical();

  explicit Scenario(int64_t frames_) : F(frames_), frames(frames_) {
    const int64_t V = body.num_vertices();
    for (int64_t f = 0; f < F; ++f) {
      joints.insert(joints.end(), body.rest_joints.begin(), body.rest_joints.end());
      for (int64_t j = 0; j < J; ++j) rot.insert(rot.end(), {1, 0, 0, 0, 1, 0, 0, 0, 1});
      vertices.insert(vertices.end(), body.rest_vertices.begin(), body.rest_vertices.begin() + 3 * V);
      orot.insert(orot.end(), {1, 0, 0, 0, 1, 0, 0, 0, 1});
      otrans.insert(otrans.end(), {0.17f, 0.5f, 0.75f});
    }
  }
  eval::MotionView view() const {
    return {&body, F, 20, joints.data(), rot.data(), vertices.data(), orot.data(), otrans.data(), &box(), &table, &frames};
  }
  float* object(int64_t f) { return otrans.data() + 3 * f; }
  float* joint(int64_t f, int j) { return joints.data() + 3 * (f * J + j); }
  void touch(int64_t a, int64_t b, int hand) {
    for (int64_t f = a; f < b; ++f) frames[f].hand_contact[hand] = true;
  }
  // The object up by `h` over frames [a, b) (eased in and out over 5 frames), held by `hand` from
  // the frame before it moves to the frame after it is down.
  void lift(int64_t a, int64_t b, double h, int hand) {
    touch(a - 6, b + 6, hand);
    for (int64_t f = a - 5; f < b + 5; ++f) {
      const double u = f < a ? double(f - a + 5) / 5 : f >= b ? double(b + 5 - f) / 5 : 1;
      object(f)[2] = float(0.75 + h * u);
    }
  }
  eval::PromptChecks check(std::vector<eval::AskedStep> steps, eval::HandLabel hand = eval::HandLabel::Either,
                           eval::EndLabel end = eval::EndLabel::Unspecified) const {
    return eval::prompt_checks(view(), {std::move(steps), hand, end});
  }
};

// The named check's result.
eval::CheckResult named(const eval::PromptChecks& c, const std::string& name) {
  for (const eval::CheckResult& r : c.checks)
    if (r.name == name) return r;
  ADD_FAILURE() << "no check " << name;
  return {};
}

TEST(Checks, TheMouthPointIsOnTheFrontOfTheFaceAtTheHeadJointsHeight) {
  const body::BodyModel& b = builtin_body();
  const std::array<double, 3> m = body::rest_mouth_point(b);
  const float* head = b.rest_joints.data() + 3 * body::kHead;
  EXPECT_NEAR(m[0], 0, 0.02);
  EXPECT_GT(m[1], head[1] + 0.07) << "in front of the head joint";
  EXPECT_LT(m[1], head[1] + 0.14);
  EXPECT_NEAR(m[2], head[2] - 0.01, 0.021);
  // Carried by the head: turned 90 degrees about z, the mouth is to the head's left.
  const float turn[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
  std::vector<float> rot(9 * J, 0.f);
  std::copy(turn, turn + 9, rot.begin() + 9 * body::kHead);
  const std::array<double, 3> p = body::posed_on_joint(b, body::kHead, m, b.rest_joints.data(), rot.data());
  EXPECT_NEAR(p[0], -(m[1] - head[1]), 1e-6);
  EXPECT_NEAR(p[2], m[2], 1e-6);
}

TEST(Checks, InteractionNeedsATouchAndATravellingObject) {
  Scenario s(60);
  EXPECT_FALSE(eval::interaction_check(s.view()).passed) << "untouched, still";
  s.touch(10, 50, 1);
  EXPECT_FALSE(eval::interaction_check(s.view()).passed) << "touched, still (a mime)";
  s.lift(20, 40, 0.1, 1);
  const eval::CheckResult c = eval::interaction_check(s.view());
  EXPECT_TRUE(c.passed);
  EXPECT_NEAR(c.value, 0.1, 1e-6);
}

TEST(Checks, LiftDrinkAndPour) {
  Scenario s(80);
  s.lift(20, 60, 0.03, 1);
  EXPECT_FALSE(named(s.check({{StepKind::Lift}}), "lift").passed) << "3 cm";
  s.lift(20, 60, 0.12, 1);
  EXPECT_TRUE(named(s.check({{StepKind::Lift}}), "lift").passed);
  EXPECT_FALSE(named(s.check({{StepKind::Drink}}), "drink").passed) << "12 cm up on the table, far from the mouth";
  EXPECT_FALSE(named(s.check({{StepKind::Pour}}), "pour").passed);
  // Brought to the mouth: the box's top 2 cm in front of the mouth.
  const std::array<double, 3> mouth = body::rest_mouth_point(s.body);
  for (int64_t f = 35; f < 45; ++f) {
    s.object(f)[0] = float(mouth[0]), s.object(f)[1] = float(mouth[1] + 0.05), s.object(f)[2] = float(mouth[2] - 0.11);
  }
  const eval::CheckResult drink = named(s.check({{StepKind::Drink}}), "drink");
  EXPECT_TRUE(drink.passed) << drink.value;
  EXPECT_LT(drink.value, 0.06);
  // Tipped over 90 degrees about x.
  for (int64_t f = 30; f < 34; ++f) {
    float* r = s.orot.data() + 9 * f;
    const float tipped[9] = {1, 0, 0, 0, 0, -1, 0, 1, 0};
    std::copy(tipped, tipped + 9, r);
  }
  const eval::CheckResult pour = named(s.check({{StepKind::Pour}}), "pour");
  EXPECT_TRUE(pour.passed);
  EXPECT_NEAR(pour.value, 90, 1e-3);
}

TEST(Checks, ShakeCountsSwingsAboutTheMovingAverage) {
  Scenario s(100);
  s.lift(20, 80, 0.2, 1);
  EXPECT_FALSE(named(s.check({{StepKind::Shake}}), "shake").passed) << "a smooth lift";
  for (int64_t f = 30; f < 70; ++f) s.object(f)[0] += float(0.03 * std::sin(2 * M_PI * 4 * f / 20.0 + 0.5));
  const eval::CheckResult c = named(s.check({{StepKind::Shake}}), "shake");
  EXPECT_TRUE(c.passed) << c.value;
  EXPECT_GE(c.value, 8);
}

TEST(Checks, PlaceInThePersonsFrameAndPutBack) {
  Scenario s(100);
  s.lift(20, 60, 0.1, 1);
  // Moved 20 cm to the person's left (-x: the body faces +y) while up, then down and left there.
  for (int64_t f = 30; f < 100; ++f) s.object(f)[0] -= float(0.2 * std::min(1.0, double(f - 30) / 20));
  const auto place = [&](eval::Direction d, std::optional<double> dist = {}) {
    return named(s.check({{StepKind::Place, d, dist}}), "place");
  };
  EXPECT_TRUE(place(eval::Direction::Left).passed);
  EXPECT_NEAR(place(eval::Direction::Left).value, 0.2, 1e-6);
  EXPECT_FALSE(place(eval::Direction::Right).passed);
  EXPECT_FALSE(place(eval::Direction::Away).passed) << "sideways, not away";
  EXPECT_TRUE(place(eval::Direction::None).passed);
  EXPECT_TRUE(place(eval::Direction::Left, 0.2).passed);
  EXPECT_FALSE(place(eval::Direction::Left, 0.5).passed) << "half the asked distance";
  EXPECT_FALSE(named(s.check({{StepKind::PutBack}}), "put_back").passed) << "20 cm from its start";
  EXPECT_TRUE(named(s.check({{StepKind::PutDown}}), "put_down").passed);
  // Turned to face -x: the person's left is now -y.
  Scenario t = s;
  for (int64_t f = 0; f < t.F; ++f) {
    const float turn[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
    std::copy(turn, turn + 9, t.rot.data() + 9 * f * J);
  }
  EXPECT_FALSE(named(t.check({{StepKind::Place, eval::Direction::Left}}), "place").passed);
  EXPECT_TRUE(named(t.check({{StepKind::Place, eval::Direction::Away}}), "place").passed) << "-x is ahead";
  // Still held at the end: not put down.
  s.touch(90, 100, 1);
  EXPECT_FALSE(named(s.check({{StepKind::PutDown}}), "put_down").passed);
  EXPECT_TRUE(named(s.check({}, eval::HandLabel::Either, eval::EndLabel::Held), "end").passed);
}

// "Move it to the left, then put it back": the place is judged where it rests on the way, not at the
// end, where the put-back brings it home.
TEST(Checks, APlaceThatLaterStepsFollowIsJudgedWhereItRestsOnTheWay) {
  Scenario s(140);
  s.lift(20, 40, 0.1, 1);  // up, 20 cm to the left (-x) on the way, down by frame 45
  for (int64_t f = 20; f < 70; ++f) s.object(f)[0] -= float(0.2 * std::min(1.0, double(f - 20) / 20));
  s.lift(70, 90, 0.1, 1);  // rests from frame 45 to 65, then up again and back home by frame 95
  for (int64_t f = 70; f < 140; ++f) s.object(f)[0] -= float(0.2 * std::max(0.0, 1 - double(f - 70) / 20));
  const std::vector<eval::AskedStep> out_and_back{
      {StepKind::Lift}, {StepKind::Place, eval::Direction::Left}, {StepKind::PutBack}};
  const eval::PromptChecks c = s.check(out_and_back, eval::HandLabel::Either, eval::EndLabel::AtStart);
  EXPECT_TRUE(named(c, "place").passed);
  EXPECT_NEAR(named(c, "place").value, 0.2, 1e-6);
  EXPECT_TRUE(named(c, "put_back").passed);
  EXPECT_TRUE(c.passed());
  // The same place as the last step is judged at the end, which is back home.
  EXPECT_FALSE(named(s.check({{StepKind::Place, eval::Direction::Left}}), "place").passed);
  EXPECT_FALSE(
      named(s.check({{StepKind::Place, eval::Direction::Right}, {StepKind::PutBack}}), "place").passed)
      << "it rested to the left, not the right";
  // Never set down on the way (carried across in the air and back): no rest to judge the place at.
  Scenario a(140);
  a.lift(20, 90, 0.1, 1);
  for (int64_t f = 20; f < 140; ++f)
    a.object(f)[0] -=
        float(0.2 * std::min({1.0, double(f - 20) / 20, std::max(0.0, 1 - double(f - 70) / 20)}));
  EXPECT_FALSE(named(a.check(out_and_back), "place").passed);
}

TEST(Checks, WhichHandHoldsItAndPassingItOver) {
  Scenario s(100);
  s.lift(20, 80, 0.15, 1);  // the right hand
  EXPECT_TRUE(named(s.check({}, eval::HandLabel::Right), "hand").passed);
  EXPECT_FALSE(named(s.check({}, eval::HandLabel::Left), "hand").passed);
  EXPECT_FALSE(named(s.check({}, eval::HandLabel::Both), "hand").passed);
  EXPECT_FALSE(named(s.check({{StepKind::Pass}}), "pass").passed);
  // The left hand takes over halfway and the right lets go.
  s.touch(45, 85, 0);
  for (int64_t f = 55; f < 100; ++f) s.frames[f].hand_contact[1] = false;
  EXPECT_TRUE(named(s.check({{StepKind::Pass}}), "pass").passed);
  EXPECT_TRUE(named(s.check({}, eval::HandLabel::Either), "hand").passed);
  // A pass's named hand is where it starts: from the right to the left, not from the left.
  EXPECT_TRUE(named(s.check({{StepKind::Pass}}, eval::HandLabel::Right), "hand").passed);
  EXPECT_FALSE(named(s.check({{StepKind::Pass}}, eval::HandLabel::Left), "hand").passed);
}

TEST(Checks, TheHandThatSlidesTheObjectAlongTheTopHoldsIt) {
  // The box slides 15 cm to the right over frames [30, 60) and is never lifted.
  Scenario s(90);
  for (int64_t f = 30; f < 90; ++f)
    s.object(f)[0] = float(0.17 + 0.15 * std::min<int64_t>(f - 30, 30) / 30.0);
  s.touch(25, 65, 0);  // the left hand pushes it
  EXPECT_TRUE(named(s.check({}, eval::HandLabel::Left), "hand").passed) << "a slide is handled";
  EXPECT_FALSE(named(s.check({}, eval::HandLabel::Right), "hand").passed);
  EXPECT_FALSE(named(s.check({{StepKind::Lift}}), "lift").passed) << "but not lifted";
  // The same slide with the left hand touching only before it starts: nobody moves it.
  for (int64_t f = 30; f < 65; ++f) s.frames[f].hand_contact[0] = false;
  EXPECT_FALSE(named(s.check({}, eval::HandLabel::Either), "hand").passed);
  // A millimetre of jitter at rest is no slide: the left hand only touching it then does not hold it.
  Scenario r(60);
  for (int64_t f = 0; f < 60; f += 2) r.object(f)[0] += 0.001f;
  r.touch(0, 60, 0);
  EXPECT_FALSE(named(r.check({}, eval::HandLabel::Left), "hand").passed);
}

TEST(Checks, InspectMeansTheHeadFacesTheLiftedObject) {
  Scenario s(60);
  s.lift(20, 40, 0.4, 1);
  const float* head = s.body.rest_joints.data() + 3 * body::kHead;
  for (int64_t f = 20; f < 40; ++f) s.object(f)[0] = head[0], s.object(f)[1] = head[1] + 0.4, s.object(f)[2] = head[2] - 0.06;
  const eval::CheckResult c = named(s.check({{StepKind::Inspect}}), "inspect");
  EXPECT_TRUE(c.passed) << c.value;
  // The head turned away (facing -x) over the whole motion.
  for (int64_t f = 0; f < s.F; ++f) {
    const float turn[9] = {0, -1, 0, 1, 0, 0, 0, 0, 1};
    std::copy(turn, turn + 9, s.rot.data() + 9 * (f * J + body::kHead));
  }
  EXPECT_FALSE(named(s.check({{StepKind::Inspect}}), "inspect").passed);
}

// Two timed steps must come in the order asked: a look before the eyes, then a shake at arm's length.
TEST(Checks, TimedStepsInTheOrderAsked) {
  Scenario s(100);
  s.lift(15, 90, 0.3, 1);
  const float* head = s.body.rest_joints.data() + 3 * body::kHead;
  for (int64_t f = 20; f < 35; ++f)
    s.object(f)[0] = head[0], s.object(f)[1] = head[1] + 0.4, s.object(f)[2] = head[2] - 0.06;
  for (int64_t f = 50; f < 80; ++f) s.object(f)[0] += float(0.03 * std::sin(2 * M_PI * 4 * f / 20.0 + 0.5));
  const eval::PromptChecks look_then_shake = s.check({{StepKind::Inspect}, {StepKind::Shake}});
  EXPECT_TRUE(named(look_then_shake, "inspect").passed);
  EXPECT_TRUE(named(look_then_shake, "shake").passed);
  EXPECT_TRUE(named(look_then_shake, "order").passed);
  const eval::PromptChecks shake_then_look = s.check({{StepKind::Shake}, {StepKind::Inspect}});
  EXPECT_FALSE(named(shake_then_look, "order").passed) << "looked at before it was shaken";
  EXPECT_FALSE(shake_then_look.passed());
  // Lifts, places and end states are not timed: no order check for one timed step among them.
  for (const eval::CheckResult& c :
       s.check({{StepKind::Lift}, {StepKind::Shake}, {StepKind::PutDown}}).checks)
    EXPECT_NE(c.name, "order");
}

TEST(Checks, FeetGlideOrStep) {
  Scenario s(60);
  EXPECT_EQ(eval::plausibility(s.view()).max_foot_glide_cm, 0);
  // The whole body slides 10 cm sideways: both feet glide.
  for (int64_t f = 0; f < s.F; ++f)
    for (int j = 0; j < J; ++j) s.joint(f, j)[0] += float(0.1 * f / (s.F - 1));
  eval::Plausibility p = eval::plausibility(s.view());
  EXPECT_NEAR(p.max_foot_glide_cm, 10, 1e-3);
  EXPECT_EQ(p.steps, 0);
  EXPECT_FALSE(p.passed());
  // A planted foot that only jitters (2 mm back and forth every frame) does not glide.
  Scenario j(60);
  for (int64_t f = 0; f < j.F; ++f) j.joint(f, 7)[0] += f % 2 ? 0.002f : -0.002f;
  EXPECT_LT(eval::plausibility(j.view()).max_foot_glide_cm, 0.5) << "its path is 24 cm, its glide 4 mm";
  // A step: the left ankle rises 8 cm over frames [20, 30) and lands 25 cm ahead.
  Scenario t(60);
  for (int64_t f = 20; f < 60; ++f) {
    const double u = std::min(1.0, (f - 20) / 10.0);
    t.joint(f, 7)[1] += float(0.25 * u);
    t.joint(f, 7)[2] += f < 30 ? float(0.08 * std::sin(M_PI * u)) : 0.f;
  }
  p = eval::plausibility(t.view());
  EXPECT_EQ(p.steps, 1);
  EXPECT_LT(p.max_foot_glide_cm, 5);
}

TEST(Checks, TheBodyAgainstTheTableSlab) {
  Scenario s(10);
  EXPECT_EQ(eval::plausibility(s.view()).table_depth_cm, 0) << "standing clear of the table";
  // The body 45 cm ahead: the thighs and belly pass through the top's near edge (0.35 m ahead).
  for (size_t i = 1; i < s.vertices.size(); i += 3) s.vertices[i] += 0.45f;
  const eval::Plausibility p = eval::plausibility(s.view());
  EXPECT_GT(p.table_depth_cm, 1);
  EXPECT_LE(p.table_depth_cm, 4) << "at most half the slab's thickness";
}

TEST(Checks, TheObjectBeforeTheFirstTouchAndAfterTheRelease) {
  Scenario s(80);
  s.lift(30, 50, 0.1, 1);  // touched over [24, 56)
  eval::Plausibility p = eval::plausibility(s.view());
  EXPECT_EQ(p.first_contact, 24);
  EXPECT_EQ(p.last_contact, 55);
  EXPECT_EQ(p.pre_contact_motion_mm, 0);
  EXPECT_EQ(p.post_release_motion_mm, 0);
  // It slides 2 cm before the hand arrives and sinks 8 mm into the top after the release.
  for (int64_t f = 5; f < 24; ++f) s.object(f)[1] += 0.02f * float(f - 5) / 19;
  for (int64_t f = 60; f < 80; ++f) s.object(f)[2] -= 0.008f;
  p = eval::plausibility(s.view());
  EXPECT_NEAR(p.pre_contact_motion_mm, 19, 1);
  EXPECT_NEAR(p.post_release_sink_mm, 8, 0.01);
  EXPECT_NEAR(p.post_release_motion_mm, 8, 0.01);
  EXPECT_FALSE(p.passed());
}

TEST(Checks, TheObjectInsideTheBodyButForTheHoldingHand) {
  Scenario s(6);
  s.touch(0, 6, 0);  // held throughout: the box's jumps below are not motion before a touch
  const eval::Plausibility rest = eval::plausibility(s.view());
  ASSERT_TRUE(rest.object_in_body_mm.has_value()) << "the built-in body is watertight";
  EXPECT_EQ(*rest.object_in_body_mm, 0) << "on the table";
  // Frame 2: the box's centre between the left hip and knee, inside the thigh (its half width 3 cm
  // against a thigh some 7 cm in radius): measured to the thigh's surface.
  const float* hip = s.joint(2, 1);
  const float* knee = s.joint(2, 4);
  for (int c = 0; c < 3; ++c) s.object(2)[c] = 0.5f * (hip[c] + knee[c]) - (c == 2 ? 0.06f : 0.0f);
  eval::Plausibility p = eval::plausibility(s.view());
  ASSERT_TRUE(p.object_in_body_mm.has_value());
  EXPECT_GT(*p.object_in_body_mm, 20);
  EXPECT_LT(*p.object_in_body_mm, 80);
  EXPECT_FALSE(p.passed());
  eval::PlausibilityLimits lax;
  lax.max_object_in_body_mm = 100;
  EXPECT_TRUE(p.passed(lax)) << "only the object in the thigh fails it";
  // In the left hand instead (its centre at the middle finger's base): the hand holds, nothing counts.
  const float* grip = s.joint(2, 25);
  for (int c = 0; c < 3; ++c) s.object(2)[c] = grip[c] - (c == 2 ? 0.06f : 0.0f);
  p = eval::plausibility(s.view());
  EXPECT_EQ(*p.object_in_body_mm, 0) << "the hand's own penetration is metrics.h's";
  EXPECT_TRUE(p.passed());
}

TEST(Checks, PostureAnglesAndLean) {
  Scenario s(5);
  eval::Plausibility p = eval::plausibility(s.view());
  EXPECT_LT(p.knee_deg, 10) << "standing";
  EXPECT_LT(p.lean_deg, 10);
  EXPECT_LT(p.hip_deg, 15);
  // The neck moved 60 degrees forward about the pelvis: a lean past the 45 degree limit.
  const float* pelvis = s.joint(2, 0);
  float* neck = s.joint(2, body::kNeck);
  const double len = std::hypot(neck[1] - pelvis[1], neck[2] - pelvis[2]);
  neck[1] = float(pelvis[1] + len * std::sin(M_PI / 3)), neck[2] = float(pelvis[2] + len * std::cos(M_PI / 3));
  p = eval::plausibility(s.view());
  EXPECT_NEAR(p.lean_deg, 60, 0.5);
  EXPECT_FALSE(p.passed());
}

TEST(Checks, LabelNamesRoundTrip) {
  for (const char* n : {"lift", "place", "drink", "inspect", "pour", "shake", "pass", "carry", "put_down", "put_back"})
    EXPECT_STREQ(eval::step_name(*eval::find_step(n)), n);
  EXPECT_FALSE(eval::find_step("juggle"));
  EXPECT_EQ(eval::find_direction("away"), eval::Direction::Away);
  EXPECT_EQ(eval::find_hand("both"), eval::HandLabel::Both);
  EXPECT_EQ(eval::find_end("at_start"), eval::EndLabel::AtStart);
}

}  // namespace
}  // namespace hoidini::test
