// The synthetic interaction generator (data/synth_motion.h, data/synth_labels.h): each action does
// what it says, measured on the motion it makes: the object rests on the table or rides rigidly on a
// holding wrist, the feet stay planted, contacts appear only on engaged hands and their local points
// lie on the object's surface; pour tilts past 60 degrees, drink brings the object to the head, pass
// changes hands, place and carry end elsewhere on the table. Same seed, same motion.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>

#include "object_library.h"
#include "body/builtin_body.h"
#include "body/skeleton.h"
#include "data/synth_labels.h"
#include "data/synth_motion.h"
#include "geometry/mesh_io.h"
#include "geometry/scene.h"
#include "support/errors.h"
#include "support/assets.h"

namespace hoidini::test {
namespace {

using body::Vec3;
using namespace geometry;

const body::BodyModel& model() {
  static const body::BodyModel& m = builtin_body();
  return m;
}
const Mesh& mesh(const std::string& name) {
  static std::map<std::string, Mesh> meshes;
  if (!meshes.count(name)) meshes[name] = load_mesh(library_mesh_file(name)).mesh;
  return meshes.at(name);
}

struct Made {
  data::SynthMotion motion;
  data::Sequence sequence;
};
Made make(data::Action action, const std::string& object, uint64_t seed, body::Side side = body::Side::Right,
          double knees = 0) {
  data::SynthOptions o;
  o.action = action;
  o.seed = seed;
  o.side = side;
  o.knees = knees;
  Made m;
  m.motion = data::make_synth_motion(model(), mesh(object), object, o);
  const Scene scene(mesh(object));
  m.sequence = data::synth_sequence(model(), scene, m.motion, {"t", "prompt", object});
  return m;
}

double lowest_z(const Mesh& m, const body::ObjectPose& o) {
  double z = 1e9;
  for (int64_t v = 0; v < m.num_vertices(); ++v) z = std::min(z, o.to_world(to_d(m.vertex(v)))[2]);
  return z;
}
double distance(const Vec3& a, const Vec3& b) {
  return norm(a - b);
}

// The invariants every action keeps.
void check_invariants(const Made& m, const std::string& object, double knees) {
  const data::SynthMotion& s = m.motion;
  const int64_t F = s.frames();
  ASSERT_GT(F, 40);
  const body::WorldPose first = body::world_pose(model(), s.poses.front());
  int64_t held = 0, contact_frames = 0;
  double knee = 0;  // the largest knee flexion (radians), hip-knee against knee-ankle
  for (int64_t f = 0; f < F; ++f) {
    const body::WorldPose w = body::world_pose(model(), s.poses[f]);
    for (int j : {7, 8, body::kLeftFoot, body::kRightFoot})
      ASSERT_LT(distance(w.joint(j), first.joint(j)), 1e-3) << "foot joint " << j << " moved at frame " << f;
    for (int side : {0, 1}) {
      const Vec3 thigh = w.joint(4 + side) - w.joint(1 + side), shin = w.joint(7 + side) - w.joint(4 + side);
      knee = std::max(knee, std::acos(std::clamp(dot(thigh, shin) / (norm(thigh) * norm(shin)), -1.0, 1.0)));
    }
    const double above = lowest_z(mesh(object), s.object[f]) - s.table.corners()[0][2];  // flat top
    if (!s.held[f]) {
      EXPECT_NEAR(lowest_z(mesh(object), s.object[f]), s.table.corners()[0][2], 1e-4) << "frame " << f;
      if (f > 0 && !s.held[f - 1]) {
        EXPECT_LT(distance(s.object[f].translation, s.object[f - 1].translation), 1e-9) << "resting object moved";
      }
    } else {
      ++held;
      EXPECT_GT(above, -1e-3) << "held object in the table at frame " << f;
    }
    for (int a = 0; a < body::kAnchors; ++a) {
      const float c = m.sequence.contacts[f * body::kAnchors + a];
      if (c > 0) {
        ++contact_frames;
        EXPECT_TRUE(s.engaged[f][a < body::kAnchorsPerHand ? 0 : 1]) << "contact on a free hand at frame " << f;
      }
    }
  }
  EXPECT_GT(held, 10);
  EXPECT_GT(contact_frames, held);  // several anchors per held frame
  // With SynthOptions::knees the knees bend as the body leans to the table (4.3 degrees standing), as
  // a person's do; without, the legs stay straight.
  if (knees > 0) {
    EXPECT_GT(knee * 180 / M_PI, 6.0);
    EXPECT_LT(knee * 180 / M_PI, 50.0);
  } else {
    EXPECT_LT(knee * 180 / M_PI, 4.5);
  }
  // Local points lie on the surface.
  const Scene scene(mesh(object));
  for (int64_t f = 0; f < F; f += 7)
    for (int a = 0; a < body::kAnchors; a += 5) {
      const float* p = m.sequence.local_points.data() + (f * body::kAnchors + a) * 3;
      EXPECT_LT(std::abs(scene.signed_distance({p[0], p[1], p[2]})), 1e-4);
    }
  // The object stays out of the body but for the holding forearms and hands: the data the checks are
  // validated on passes this one (eval/plausibility.h's object_in_body_mm; on the bent knees of the
  // embedded model's data, the whole evaluation being the slow part of this test).
  if (knees > 0) {
    const eval::Plausibility p = data::evaluate_sequence(model(), scene, m.sequence).plausibility;
    ASSERT_TRUE(p.object_in_body_mm.has_value());
    EXPECT_LE(*p.object_in_body_mm, eval::PlausibilityLimits{}.max_object_in_body_mm);
  }
  // Held frames keep the object fixed in the holding wrist's frame (checked on a single-hand holder).
  if (s.hand != "both") {
    const int wrist = body::arm_joints(s.side).wrist;
    bool have = false;
    Vec3 local0{};
    for (int64_t f = 0; f < F; ++f) {
      if (!s.held[f]) continue;
      const body::WorldPose w = body::world_pose(model(), s.poses[f]);
      const Vec3 local = body::mat_vec(body::transpose(w.rotation(wrist)), s.object[f].translation - w.joint(wrist));
      if (!have) local0 = local, have = true;
      EXPECT_LT(distance(local, local0), 1e-6) << "object slid in the hand at frame " << f;
    }
  }
}

TEST(Synth, EveryActionKeepsItsInvariants) {
  for (data::Action a : data::kActions) {
    const std::string object = a == data::Action::Carry ? "box" : "mug";
    for (double knees : {0.0, 1.0}) {
      SCOPED_TRACE(std::string(data::action_name(a)) + (knees > 0 ? ", knees bent" : ""));
      check_invariants(make(a, object, 3, body::Side::Right, knees), object, knees);
    }
  }
}

TEST(Synth, SameSeedSameMotionOtherSeedOtherMotion) {
  const Made a = make(data::Action::Lift, "can", 11), b = make(data::Action::Lift, "can", 11),
             c = make(data::Action::Lift, "can", 12);
  EXPECT_EQ(a.sequence.pose, b.sequence.pose);
  EXPECT_EQ(a.sequence.object_trans, b.sequence.object_trans);
  EXPECT_NE(a.sequence.pose, c.sequence.pose);
}

TEST(Synth, PourTiltsPastSixtyDegrees) {
  const Made m = make(data::Action::Pour, "bottle", 5);
  double tilt = 0;
  for (const auto& o : m.motion.object) tilt = std::max(tilt, std::acos(std::clamp(o.rotation[8], -1.0, 1.0)));
  EXPECT_GT(tilt, 60 * M_PI / 180);
}

TEST(Synth, DrinkBringsTheObjectToTheHead) {
  for (body::Side side : {body::Side::Left, body::Side::Right}) {
    const Made m = make(data::Action::Drink, "mug", 7, side);
    double nearest = 1e9;
    for (int64_t f = 0; f < m.motion.frames(); ++f) {
      const Vec3 head = body::world_pose(model(), m.motion.poses[f]).joint(body::kHead);
      const Mesh& mug = mesh("mug");
      for (int64_t v = 0; v < mug.num_vertices(); v += 10)
        nearest = std::min(nearest, distance(m.motion.object[f].to_world(to_d(mug.vertex(v))), head));
    }
    EXPECT_LT(nearest, 0.15) << body::side_name(side);
  }
}

TEST(Synth, PassChangesHandsAndPlaceEndsElsewhere) {
  const Made pass = make(data::Action::Pass, "can", 2, body::Side::Right);
  bool both = false;
  for (const auto& e : pass.motion.engaged) both = both || (e[0] && e[1]);
  EXPECT_TRUE(both);
  EXPECT_LT(pass.motion.object.back().translation[0], -0.05);  // put down on the left
  for (data::Action a : {data::Action::Place, data::Action::Carry}) {
    const Made m = make(a, "box", 4);
    EXPECT_GT(distance(m.motion.object.front().translation, m.motion.object.back().translation), 0.1);
  }
}

TEST(Synth, PromptsNameActionObjectAndHand) {
  std::set<std::string> phrasings;
  for (uint64_t k = 0; k < 3; ++k) phrasings.insert(data::synth_prompt(data::Action::Drink, "wine_glass", body::Side::Left, k));
  EXPECT_EQ(phrasings.size(), 3u);
  for (const std::string& p : phrasings) {
    EXPECT_NE(p.find("wine glass"), std::string::npos) << p;
    EXPECT_NE(p.find("left"), std::string::npos) << p;
  }
  EXPECT_NE(data::synth_prompt(data::Action::Pass, "mug", body::Side::Right, 0).find("left"), std::string::npos);
}

TEST(Synth, RefusesWhatDoesNotFit) {
  data::SynthOptions o;
  o.action = data::Action::Pour;
  EXPECT_TRUE(contains(error_of([&] { data::make_synth_motion(model(), mesh("phone"), "phone", o); }), "does not fit"));
  EXPECT_TRUE(contains(error_of([] { data::parse_action("juggle"); }), "one of lift"));
}

}  // namespace
}  // namespace hoidini::test
