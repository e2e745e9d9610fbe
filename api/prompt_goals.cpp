#include "prompt_goals.h"

#include <algorithm>
#include <cmath>
#include <iterator>

#include "body/face.h"
#include "body/pose.h"
#include "body/skeleton.h"
#include "nn/check.h"

namespace hoidini::api {

namespace {

using body::Mat3;
using body::Vec3;
using geometry::operator+;
using geometry::operator-;
using geometry::operator*;
using geometry::dot;

constexpr double kReach = 0.7;            // m from the start pelvis, horizontally, for a moved object
constexpr double kTableMargin = 0.01;     // m between a moved object's base and the table's edges
constexpr double kBaseBand = 0.01;        // m above the object's lowest point: its base
constexpr double kShortestMove = 0.06;    // m: a move is not shortened below this (the checks ask 5 cm)
constexpr double kDrinkTilt = 30, kTallDrinkTilt = 15, kPourTilt = 85;  // degrees
constexpr double kRimBand = 0.005, kLipGap = 0.01;  // m: the top's band that is the rim; rim to mouth
constexpr double kPourRise = 0.2;         // m above the start
constexpr double kShakeAhead = 0.35, kShakeSide = 0.12, kShakeBelowMouth = 0.4, kShakeSwing = 0.05;  // m
constexpr int kShakeGoals = 6, kShakeEvery = 3;  // frames apart: ~3.3 Hz strokes at 20 fps
// m above the start, a lift asked for alone: by default, "a little", "high"; a stated height is
// kept within [kShortestMove, kHighestLift]
constexpr double kLiftRise = 0.2, kLittleLift = 0.1, kHighLift = 0.35, kHighestLift = 0.45;
// The lift's goals, as fractions of the frames after the still start: a lift alone holds it up late;
// one that then puts it somewhere is up earlier, so that it comes down before the end's rest goals.
constexpr double kLiftAt = 0.6, kLiftUntil = 0.8, kCarriedLiftAt = 0.35, kCarriedLiftUntil = 0.55;
// A move that then goes back rests at its spot mid-way, over these fractions (a goal at each), for
// the move to be seen at rest on the table before it goes home.
constexpr double kAwayRest[] = {0.45, 0.525, 0.6};
constexpr double kPassAhead = 0.35, kPassBelowMouth = 0.35;  // m, the hand-over's centre from the pelvis, mouth
constexpr double kInspectAhead = 0.3, kInspectSide = 0.05, kInspectAboveMouth = 0.02;  // m, the centre from the mouth
// The end spot is held over the last kRestFrames frames, a goal every kRestEvery: the check of a
// put-down wants the object still over the last 0.5 s, and the hand lets go in the last
// kReleaseFrames of them (measured: with goals at F - 11 and F - 1 alone the object still slid
// 7 mm there, docs/results.md).
constexpr int64_t kRestFrames = 14, kRestEvery = 7;

// The scene at the start: the person's frame and the body's pelvis and mouth.
struct Start {
  Vec3 forward, right, pelvis, mouth;
};

Start start_of(const diffusion::SceneSpec& scene, const body::BodyModel& body) {
  const body::WorldPose w = body::world_pose(body, diffusion::standing_pose(body, scene.start));
  std::vector<float> joints(w.joints.begin(), w.joints.end()), rot(w.global.begin(), w.global.end());
  Start s;
  s.forward = {-std::sin(scene.start.yaw), std::cos(scene.start.yaw), 0};
  s.right = {s.forward[1], -s.forward[0], 0};
  s.pelvis = w.joint(0);
  s.mouth = body::posed_on_joint(body, body::kHead, body::rest_mouth_point(body), joints.data(), rot.data());
  return s;
}

double horizontal(const Vec3& v) { return std::hypot(v[0], v[1]); }

class Builder {
 public:
  Builder(const nn::PromptReading& r, const diffusion::SceneSpec& scene, const geometry::Mesh& mesh,
          const body::BodyModel& body, int64_t frames)
      : r_(r), scene_(scene), mesh_(mesh),
        pose_(scene.object ? *scene.object : diffusion::default_object_pose(mesh, scene.table, scene.start)),
        box_(geometry::bounds(mesh)),
        s_(start_of(scene, body)),
        frames_(frames) {
    for (int64_t v = 0; v < mesh.num_vertices(); ++v)
      if (mesh.vertex(v)[2] <= box_.lo[2] + kBaseBand) base_.push_back(geometry::to_d(mesh.vertex(v)));
    const Vec3 to_object = pose_.translation - s_.pelvis;
    side_ = r.hand == "left" ? -1 : r.hand == "right" ? 1 : (dot(to_object, s_.right) < 0 ? -1 : 1);
  }

  PromptGoals build() {
    if (frames_ <= kStillFrames + 4) return {};
    const bool back = r_.end == "at_start";
    if (r_.relocate) relocate(back);
    // A move's own end goals put it down where it goes.
    if (back || (r_.end == "on_table" && !r_.relocate)) rest_at(pose_.translation, back ? "put it back" : "put it down");
    if (r_.asks("drink")) drink();
    if (r_.asks("pour")) pour();
    if (r_.asks("shake")) shake();
    if (r_.asks("inspect")) inspect();
    if (r_.asks("lift") && !raised_by_another_step()) {
      if (r_.relocate && back) {
        lift_out_and_back();
      } else {
        lift();
      }
    }
    if (r_.end == "held" && !r_.relocate) hold_at_end();
    out_.second_hand.right = {float(s_.right[0]), float(s_.right[1]), float(s_.right[2])};
    if (r_.asks("pass")) {
      pass();
    } else if (r_.hand == "both" || r_.asks("carry")) {
      out_.second_hand.hands = dno::Hands::Both;
      out_.said.push_back("prompt: asks for both hands: the other hand takes the mirror of the plan's grasp");
    } else if (named_hand() >= 0) {
      out_.second_hand.hands = dno::Hands::Named;
      out_.second_hand.named = named_hand();
      out_.said.push_back("prompt: names the " + r_.hand + " hand: it takes the mirror of any grasp of the other");
    }
    return std::move(out_);
  }

 private:
  // A step whose own goals hold the object up (the lift is then theirs to make).
  bool raised_by_another_step() const {
    for (const char* a : {"drink", "pour", "shake", "inspect", "pass"})
      if (r_.asks(a)) return true;
    return false;
  }

  int named_hand() const { return r_.hand == "left" ? 0 : r_.hand == "right" ? 1 : -1; }
  int64_t frame(double u) const { return kStillFrames + std::llround(u * double(frames_ - 1 - kStillFrames)); }

  void add(int64_t f, const Vec3& t, const Mat3* rot = nullptr) {
    dno::GoalTarget g{f, t, std::nullopt};
    if (rot) g.rotation = *rot;
    out_.goals.push_back(g);
  }

  // At t over the last kRestFrames frames (after the start's still frames), so the hand has time to
  // let go.
  void add_at_end(const Vec3& t) {
    const int64_t first = std::max(kStillFrames, frames_ - 1 - kRestFrames);
    for (int64_t f = first; f < frames_ - 1; f += kRestEvery) add(f, t);
    add(frames_ - 1, t);
    out_.release_from = std::max(first + 1, frames_ - kReleaseFrames);
  }

  std::string frames_said(size_t from) const {
    std::string s;
    for (size_t i = from; i < out_.goals.size(); ++i) s += (s.empty() ? "" : ", ") + std::to_string(out_.goals[i].frame);
    return s;
  }

  // Where the object ends, as it asks to (put it back, put it down).
  void rest_at(const Vec3& t, const char* what) {
    const size_t from = out_.goals.size();
    add_at_end(t);
    out_.said.push_back(detail::concat("prompt: asks to ", what, ": goals where the object starts at frames ",
                                       frames_said(from)));
  }

  Vec3 direction(const std::string& d) const {
    if (d == "left") return -1.0 * s_.right;
    if (d == "right") return s_.right;
    if (d == "toward") return -1.0 * s_.forward;
    return s_.forward;
  }

  // How far the object can go along u (<= want): every vertex of its base still over the table
  // (kTableMargin inside its edges, or no closer to them than at the start), the base within reach.
  double room(const Vec3& u, double want) const {
    const auto margin = [&](double d) {
      double m = 1e30;
      for (const Vec3& v : base_) m = std::min(m, scene_.table.edge_distance(pose_.to_world(v) + d * u));
      return m;
    };
    const double need = std::min(kTableMargin, margin(0));
    const auto fits = [&](double d) {
      return margin(d) >= need && horizontal(pose_.translation + d * u - s_.pelvis) <= kReach;
    };
    double s = want;
    while (s > kShortestMove && !fits(s)) s -= 0.01;
    return std::max(s, kShortestMove);
  }

  // At its spot at the end, or, when it is to go back, at rest there mid-way (kAwayRest).
  void relocate(bool back) {
    const double want = r_.distance_m > 0 ? r_.distance_m : kDefaultMove;
    std::string named = r_.direction;
    if (named.empty()) {  // the direction with the most room
      double best = -1;
      for (const char* d : {"right", "left", "away", "toward"})
        if (const double s = room(direction(d), want); s > best + 1e-9) best = s, named = d;
    }
    const Vec3 u = direction(named);
    const double s = room(u, want);
    const Vec3 t = pose_.translation + s * u;
    const size_t from = out_.goals.size();
    if (back) {
      for (const double u : kAwayRest) add(frame(u), t);
      out_.rest_between = {frame(kAwayRest[0]), frame(kAwayRest[std::size(kAwayRest) - 1]) + 1};
    } else {
      add_at_end(t);
    }
    out_.said.push_back(detail::concat("prompt: asks to move it ", named, r_.direction.empty() ? " (the most room)" : "",
                                       ": goals ", std::lround(100 * s), " cm that way at frames ", frames_said(from)));
  }

  void drink() {
    const double height = box_.size()[2];
    const double tilt = (height > 0.15 ? kTallDrinkTilt : kDrinkTilt) * M_PI / 180;
    const Mat3 rot = body::mul(body::axis_angle_matrix(s_.right, tilt), pose_.rotation);
    // The near rim: of the vertices within kRimBand of the top, the one nearest the person once tilted.
    Vec3 rim{};
    double nearest = 1e30;
    for (int64_t v = 0; v < mesh_.num_vertices(); ++v) {
      if (mesh_.vertex(v)[2] < box_.hi[2] - kRimBand) continue;
      const Vec3 p = body::mat_vec(rot, geometry::to_d(mesh_.vertex(v)));
      if (dot(p, s_.forward) < nearest) nearest = dot(p, s_.forward), rim = p;
    }
    const Vec3 t = s_.mouth + kLipGap * s_.forward - rim;
    const size_t from = out_.goals.size();
    add(frame(0.6), t, &rot);
    add(frame(0.75), t, &rot);
    // Phase 2 moves the body with the object fixed: between the goals the mouth is held where they
    // put it, kLipGap toward the person from the near rim (in the object's frame: R^T (mouth - t)).
    out_.mouth = {frame(0.6), frame(0.75), body::mat_vec(body::transpose(rot), s_.mouth - t)};
    out_.said.push_back("prompt: asks to drink: goals with the rim at the mouth at frames " +
                        frames_said(from) + ", the mouth held at it between them");
  }

  void pour() {
    const Mat3 rot = body::mul(body::axis_angle_matrix(s_.forward, -side_ * kPourTilt * M_PI / 180), pose_.rotation);
    const Vec3 t = pose_.translation + Vec3{0, 0, kPourRise};
    const size_t from = out_.goals.size();
    add(frame(0.55), t, &rot);
    add(frame(0.75), t, &rot);
    out_.said.push_back("prompt: asks to pour: goals tipped toward the midline at frames " + frames_said(from));
  }

  void shake() {
    Vec3 c = s_.pelvis + kShakeAhead * s_.forward + (side_ * kShakeSide) * s_.right;
    c[2] = s_.mouth[2] - kShakeBelowMouth;
    const size_t from = out_.goals.size();
    for (int k = 0; k < kShakeGoals; ++k) {
      const int64_t f = frame(0.45) + k * kShakeEvery;
      if (f >= frames_) break;
      add(f, c + ((k % 2 ? -1.0 : 1.0) * kShakeSwing) * s_.right);
    }
    out_.said.push_back("prompt: asks to shake: goals swinging side to side at frames " + frames_said(from));
  }

  // m above the start, as the words say
  double lift_rise() const {
    return r_.distance_m > 0 && !r_.relocate ? std::clamp(r_.distance_m, kShortestMove, kHighestLift)
           : r_.degree == "little"           ? kLittleLift
           : r_.degree == "high"             ? kHighLift
                                             : kLiftRise;
  }

  // Still in the hand at the end ("and keep holding it"): above its start at the last frame, as a lift
  // holds it, so that it is neither put down nor left hanging where another step took it.
  void hold_at_end() {
    const size_t from = out_.goals.size();
    const double rise = lift_rise();
    add(frames_ - 1, pose_.translation + Vec3{0, 0, rise});
    out_.said.push_back(detail::concat("prompt: asks to keep holding it: a goal ", std::llround(100 * rise),
                                       " cm above its start at frame ", frames_said(from)));
  }

  // Up as high as the words say: straight up when nothing follows it; when the object is to end
  // somewhere (put down, back, moved there), earlier, on the straight line from the start spot to
  // that end spot, so it is carried there raised rather than pushed along the top.
  void lift() {
    const double rise = lift_rise();
    const size_t from = out_.goals.size();
    if (from == 0) {
      const Vec3 t = pose_.translation + Vec3{0, 0, rise};
      add(frame(kLiftAt), t);
      add(frame(kLiftUntil), t);
    } else {  // the end goals come first (build): the earliest is where the object ends
      // too short a window to raise it and come down before the end's goals: those alone
      if (frame(kCarriedLiftUntil) + kRestEvery > out_.goals.front().frame) return;
      const Vec3 a = pose_.translation, b = out_.goals.front().translation;
      const double span = double(out_.goals.front().frame - kStillFrames);
      for (const double u : {kCarriedLiftAt, kCarriedLiftUntil}) {
        const int64_t f = frame(u);
        add(f, a + (double(f - kStillFrames) / span) * (b - a) + Vec3{0, 0, rise});
      }
    }
    out_.said.push_back(detail::concat("prompt: asks to lift it: goals ", std::llround(100 * rise),
                                       " cm above its start at frames ", frames_said(from)));
  }

  // A lift of a move that goes back (relocate's rest mid-way comes first, then the end's rest at
  // the start, build): raised half way out to the spot, and half way home when there is time
  // (kRestEvery frames either side) between the two rests.
  void lift_out_and_back() {
    const double rise = lift_rise();
    const size_t from = out_.goals.size();
    const size_t away = std::size(kAwayRest);
    const dno::GoalTarget &spot = out_.goals.front(), &left = out_.goals[away - 1], &home = out_.goals[away];
    const Vec3 up{0, 0, rise}, half = 0.5 * (spot.translation + pose_.translation);
    const int64_t out = (kStillFrames + spot.frame) / 2, in = (left.frame + home.frame) / 2;
    if (out - kStillFrames >= kRestEvery && spot.frame - out >= kRestEvery) add(out, half + up);
    if (in - left.frame >= kRestEvery && home.frame - in >= kRestEvery) add(in, half + up);
    out_.said.push_back(detail::concat("prompt: asks to lift it: goals ", std::llround(100 * rise),
                                       " cm up on the way out and back at frames ", frames_said(from)));
  }

  // Handed over before the chest on the midline, where both hands reach it; the second hand takes the
  // mirror of the first's grasp there (dno/second_hand.h).
  void pass() {
    Vec3 c = s_.pelvis + kPassAhead * s_.forward;
    c[2] = s_.mouth[2] - kPassBelowMouth;
    const Vec3 centre = body::mat_vec(pose_.rotation, box_.center());
    const int64_t at = frame(0.5);
    const size_t from = out_.goals.size();
    add(at - dno::kPassOverlap, c - centre);
    add(at + dno::kPassOverlap, c - centre);
    out_.second_hand.hands = dno::Hands::Pass;
    out_.second_hand.pass_at = at;
    out_.second_hand.named = named_hand();
    out_.said.push_back(detail::concat("prompt: asks to pass it: goals before the chest at frames ", frames_said(from),
                                       ", the other hand takes it at frame ", at));
  }

  // Held up before the eyes, on the hand's side: its centre a forearm's length in front of the face.
  void inspect() {
    Vec3 c = s_.mouth + kInspectAhead * s_.forward + (side_ * kInspectSide) * s_.right;
    c[2] += kInspectAboveMouth;
    const Vec3 centre = body::mat_vec(pose_.rotation, box_.center());
    const size_t from = out_.goals.size();
    add(frame(0.55), c - centre);
    add(frame(0.75), c - centre);
    out_.said.push_back("prompt: asks to look at it: goals before the eyes at frames " + frames_said(from));
  }

  const nn::PromptReading& r_;
  const diffusion::SceneSpec& scene_;
  const geometry::Mesh& mesh_;
  const body::ObjectPose pose_;
  const geometry::Bounds box_;
  const Start s_;
  const int64_t frames_;
  std::vector<Vec3> base_;  // the vertices of the object's base (mesh frame)
  int side_ = 1;
  PromptGoals out_;
};

}  // namespace

PromptGoals prompt_goals(const nn::PromptReading& reading, const diffusion::SceneSpec& scene,
                         const geometry::Mesh& mesh, const body::BodyModel& body, int64_t frames) {
  return Builder(reading, scene, mesh, body, frames).build();
}

}  // namespace hoidini::api
