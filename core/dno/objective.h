// The task loss of one autoregressive segment (spec 10.3, 11): the segment's sample is appended to
// the buffer so far, the whole buffer is de-normalised and decoded (the root integration is
// cumulative, so earlier frames matter), and the phase's weighted loss terms are computed on the
// segment's frames; the gradient goes back through decode and de-normalisation to the segment's
// features (earlier frames are constants).
//
// Three objectives:
//   Object  phase 1: object above the table, goal poses, keep the object static without contact,
//           the object out of the sample's body but for its arms and hands (losses/body_object.h);
//   Human   phase 2: contact with the targets of a fixed ContactPlan (phase 1's contact pairs,
//           snapped to the object template and posed by phase 1's object; optionally refit to the
//           hand's shape every few steps, contact_refit.h), hand penetration against that posed
//           object and between the hands, the rest of the body out of it, the mouth at its rim
//           where the prompt drinks (losses/mouth.h), arms above and torso beside the table, joint
//           jitter and foot skate on the segment plus its previous frame (FK, not the features);
//   Both    single phase and classifier guidance: both lists, the targets rebuilt at every call from
//           the sample's own contact pairs and object pose, held constant (spec 10.4).
#pragma once

#include <algorithm>
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "body/body_model.h"
#include "body/skinning.h"
#include "diffusion/sampler.h"
#include "geometry/mesh.h"
#include "geometry/table.h"
#include "losses/body_object.h"
#include "losses/body_vertices.h"
#include "losses/mouth.h"
#include "losses/object_losses.h"
#include "losses/penetration.h"
#include "losses/release.h"
#include "nn/arena.h"
#include "repr/normalizer.h"

namespace hoidini::dno {

using nn::CView;
using nn::View;

// The loss terms, in the order of every log (docs/dno.md, losses.csv).
enum Term : int {
  kObjectTable,  // phase 1 AboveTableLoss
  kGoal,         // phase 1 goal poses (Similar6DoF / Specific6DoF), summed over the goals
  kStatic,       // phase 1 KeepObjectStaticLoss
  kContact,      // phase 2 HandsContactLoss
  kPenetration,  // phase 2 HandIntersectionLoss
  kBodyTable,    // phase 2 HoiAboveTableLoss
  kSideTable,    // phase 2 HoiSideTableLoss
  kJitter,       // phase 2 JointsJitterLoss
  kFootSkate,    // phase 2 FootSkateLoss
  kRelease,      // phases 2 and 3 (ours): the hands clear of the object where the plan releases it
  kFootPlant,    // phase 2 (ours): a planted ankle stays where it was planted
  kBodyObject,   // phases 1 and 2 (ours): the object out of the body but for the arms and hands
  kMouth,        // phase 2 (ours; phase 3 records it): the mouth at the rim where the prompt drinks
  kTerms
};
const char* term_name(int term);

// The weights of spec 11.1 (phase 1) and 11.2 (phase 2), the reference's values.
struct LossWeights {
  double object_table = 1.2, goal = 0.5, keep_static = 0.9;
  double contact = 0.95, penetration = 0.05, body_table = 0.2, side_table = 0.2, jitter = 8e-5, foot_skate = 0.5;
  double release = 1.0;  // ours (losses/release.h): the contact term's scale, both are distances in m
  double foot_plant = 1.0;  // ours (losses/motion_losses.h), docs/decisions.md "Planted feet"
  // ours (losses/body_object.h), docs/decisions.md "The object out of the legs and torso"
  double body_object = 30;
  double mouth = 1;  // ours (losses/mouth.h), docs/decisions.md "The cup at the mouth"
  std::array<double, kTerms> by_term() const;
};

inline constexpr int64_t kObjectLossPoints = 1000;   // spec 10.3: vertices sampled for phase 1
inline constexpr int64_t kObjectTemplateFaces = 3000;  // spec 12.6: snapping and penetration

// What the losses know of the job's scene, built once: the body's loss subset, the table, the object's
// phase-1 points and its closed template.
struct LossScene {
  // The object mesh in its rest (mesh) frame; `seed` picks the phase-1 vertices. Throws Error when the
  // mesh has no faces.
  LossScene(const body::BodyModel& body, const geometry::Mesh& object, const geometry::Table& table, uint64_t seed,
            double fps = 20);
  const body::BodyModel& body;
  losses::BodyLossVertices layout;
  body::SkinSet skin;  // layout.ids
  geometry::Table table;
  std::vector<float> object_points;  // [n, 3], n = min(1000, vertices), sampled without replacement
  geometry::Mesh object_template;    // the mesh decimated to 3000 faces (closed meshes stay closed)
  // The template vertices a hand can touch [M, 3]: contact points snap to these (docs/dno.md).
  std::vector<float> contact_vertices;
  losses::HandPenetration penetration;
  std::vector<losses::BodyCapsule> capsules;  // losses/body_object.h
  std::optional<std::array<double, 3>> mouth;  // the body's rest mouth point (body/face.h); unset: none
  nn::CView<float> contact_view() const {
    return {contact_vertices.data(), nn::Shape{static_cast<int64_t>(contact_vertices.size() / 3), 3}};
  }
  double fps;
};

// The vertices of a closed mesh a hand can reach: from the vertex, the ray along its outward normal
// and at least 3 of the 4 rays tilted 45 degrees from it leave the mesh without a hit. This drops a
// cavity's inner wall and deep floor (the library mug's, a glass's), where the model's blurred
// contact points otherwise snap (measured: 95% of a mug drink's targets, docs/dno.md). All vertices
// when none qualifies.
std::vector<float> reachable_vertices(const geometry::Mesh& mesh);

// A drink: over output frames [first, last] the body's mouth is held at `place`, a point of the
// object's rest frame posed by the plan (losses/mouth.h). Set by the job layer (api/prompt_goals.h).
struct MouthGoal {
  int64_t first = -1, last = -1;  // -1: no drink
  std::array<double, 3> place{};  // m, the object's rest frame
  bool active() const { return first >= 0 && last >= first; }
};

// What phase 2 realises, per sample and absolute frame: phase 1's object pose and contact pairs (the
// local points refit to the hand during phase 2 when the objective refits, contact_refit.h).
struct ContactPlan {
  int64_t batch = 0, frames = 0;
  std::vector<float> object_rot;    // [B, frames, 3, 3]
  std::vector<float> object_trans;  // [B, frames, 3]
  std::vector<float> contacts;      // [B, frames, 60]
  std::vector<float> local_points;  // [B, frames, 60, 3] object rest frame
  // [B, frames]: the hands that are to have let go of the object (losses::kRelease*: both after
  // release_hands, the first hand after a hand-over, second_hand.h); empty: nowhere.
  std::vector<uint8_t> release;
  MouthGoal mouth;  // where the prompt drinks (losses/mouth.h)
};

// Whether a plan's contact value counts as a label on: the plan's own reading of a contact (0.5),
// for deciding which frames hold the object (the contact term weighs anchors above
// losses::kContactThreshold, 0.4).
inline bool label_on(float contact) { return contact > 0.5f; }
// The labels on among the n contact values from c (a plan row: kAnchors; a hand's: kAnchorsPerHand).
inline int64_t labels_on(const float* c, int64_t n) { return std::count_if(c, c + n, label_on); }

// From output frame `from` on, the plan releases the object: no contact labels, and the release term
// (losses/release.h) keeps the hands clear of it. For prompts that leave the object resting at the
// end (api/prompt_goals.h).
void release_hands(ContactPlan& plan, int64_t from);

// The plan of normalised features [B, frames, 721] decoded with decode_tfm [B, 4, 4].
ContactPlan plan_from_features(CView<float> features, CView<float> decode_tfm, const repr::Normalizer& normalizer);

// The nearest-neighbour baseline (spec 10.4, with the fix of spec 16.3): every local point becomes the
// template vertex nearest to the anchor of the body of `features` (the phase-1 result), taken into the
// object's rest frame with the plan's own pose (rotation and translation in their places). Contact
// values stay. Runs once, after phase 1.
void nearest_neighbour_contacts(ContactPlan& plan, CView<float> features, CView<float> decode_tfm,
                                const repr::Normalizer& normalizer, const LossScene& scene);

enum class Objective { Object, Human, Both };

// Where a contact refit puts the active points (contact_refit.h): the plan's layout carried by the
// hand's (phase 2), or each active anchor's own nearest reachable vertex (phase 3, grasp_refine.h).
enum class RefitTargets { PlanLayout, NearestToHand };

template <class T>
class SegmentObjective {
 public:
  // scene, normalizer, decode_tfm [B, 4, 4] and plan outlive the objective; plan is required for
  // Human and ignored otherwise; goals are batched over the B samples (object_losses.h), copied.
  // refit_every > 0 (Human only): after every refit_every calls of a segment the plan's active
  // contact points of its frames are re-derived from the hand (contact_refit.h, as `refit` says)
  // and written into the plan.
  SegmentObjective(const LossScene& scene, const repr::Normalizer& normalizer, CView<float> decode_tfm,
                   Objective objective, const LossWeights& weights,
                   const std::vector<losses::GoalPose>& goals, ContactPlan* plan, int64_t refit_every = 0,
                   RefitTargets refit = RefitTargets::PlanLayout);

  // x [B, P, 721], the segment's sample (normalised) following frames [0, in.start) of in.history.
  // losses [B] gets each sample's weighted sum, terms [B * kTerms] the unweighted terms, and d_x
  // [B, P, 721] the gradient of the sum of losses (written).
  void operator()(CView<T> x, const diffusion::SegmentInput<T>& in, std::vector<double>& losses,
                  std::vector<double>& terms, View<T> d_x);
  // The contact refits done so far, over every segment.
  int64_t refits() const { return refits_; }

 private:
  const LossScene& scene_;
  const repr::Normalizer& normalizer_;
  CView<float> decode_tfm_;
  Objective objective_;
  std::array<double, kTerms> weights_;
  std::vector<losses::GoalPose> goals_;
  ContactPlan* plan_;
  int64_t refit_every_;
  RefitTargets refit_targets_;
  // The decoded buffer of one call, the gradients of its fields and the terms' sink (objective.cpp).
  struct Call;
  // The call's stages, in order: decode the history + x, the object terms, the human terms (FK and
  // skinning, the contact targets, the terms, back to the rotations), back to d_x.
  void decode(Call& c, CView<T> x, const diffusion::SegmentInput<T>& in);
  void object_terms(Call& c);
  void human_terms(Call& c);
  void release_term(Call& c, CView<T> verts, CView<T> rot, CView<T> trans, View<T> d_verts);
  void object_body_term(Call& c, CView<T> joints, CView<T> grot, CView<T> points, View<T> d_joints,
                        View<T> d_grot, View<T> d_points);
  void object_body_phase1(Call& c, CView<T> points, View<T> d_points);
  // Frames [first, first + count) of every sample's window ([B * count, ...], scratch arena): the
  // call's local rotations and root translations, and their forward kinematics.
  struct Posed {
    View<T> lrot, trans, grot, joints;
  };
  // The mouth term on the segment's bones (joints [B * P, 52, 3], grot), its gradient back through
  // the window's FK (window: pose_frames of the previous frame and the segment) to c.d_lrot.
  void mouth_term(Call& c, const Posed& window, CView<T> joints, CView<T> grot, CView<T> rot, CView<T> trans);
  Posed pose_frames(Call& c, int64_t first, int64_t count);
  // The segment's contact targets [B, P, 60, 3] with the frames' object poses, labels and points
  // (the plan's, refit as due, or the sample's own), from the segment's body vertices [B, P, m, 3].
  void contact_targets(Call& c, CView<T> verts, View<T> rot, View<T> trans, View<T> contacts, View<T> local,
                       View<T> targets);
  void decode_backward(Call& c, View<T> d_x);
  // Writes the refit points of the segment's frames [start, start + n) into the plan from the body
  // vertices [B, n, m, 3] and the plan's segment arrays (contacts [B, n, 60], rot, trans).
  void refit_plan(CView<T> verts, CView<T> contacts, CView<T> rot, CView<T> trans, int64_t start, int64_t n);
  nn::Arena scratch_;  // every per-call array (its blocks stay: no allocation after the first call)
  // Human: the plan's targets of the segment starting at cached_start_ (constants between refits),
  // the plan's own snapped targets at the segment's first call (what a PlanLayout refit is anchored
  // to) and the calls so far.
  std::vector<T> cached_targets_, snapped_targets_;
  int64_t cached_start_ = -1, calls_ = 0, refits_ = 0;
};

}  // namespace hoidini::dno
