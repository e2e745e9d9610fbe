#include "dno/second_hand.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "geometry/mesh.h"
#include "losses/contact.h"
#include "nn/check.h"

namespace hoidini::dno {

namespace {

using body::kAnchors;
using body::kAnchorsPerHand;

// Labels of hand h (0 left, 1 right) in a row of the plan's contacts.
int64_t hand_labels(const float* contacts, int h) { return labels_on(contacts + h * kAnchorsPerHand, kAnchorsPerHand); }

// The mirror image of hand A's grasp in the object's rest frame, snapped to the reachable vertices.
class Mirror {
 public:
  Mirror(const LossScene& scene, const std::array<int32_t, kAnchors>& anchor_of, const float* ref_rot,
         const std::array<float, 3>& right)
      : vertices_(scene.contact_view()), anchor_of_(anchor_of) {
    const geometry::Bounds box = geometry::bounds(scene.object_template);
    double len = 0;
    for (int j = 0; j < 3; ++j) {
      centre_[j] = 0.5 * (box.lo[j] + box.hi[j]);
      normal_[j] = ref_rot[j] * right[0] + ref_rot[3 + j] * right[1] + ref_rot[6 + j] * right[2];  // R^T right
      len += normal_[j] * normal_[j];
    }
    for (double& n : normal_) n /= std::sqrt(len);
  }

  // Row `to` gets, for hand `from`'s anchors of row `src`, the other hand's mirrored labels and points.
  void copy(const float* src_contacts, const float* src_points, int from, float* contacts, float* points) const {
    for (int i = from * kAnchorsPerHand; i < (from + 1) * kAnchorsPerHand; ++i) {
      const int32_t m = anchor_of_[size_t(i)];
      contacts[m] = src_contacts[i];
      snap(src_points + 3 * i, points + 3 * m);
    }
  }

 private:
  void snap(const float* p, float* out) const {
    double d = 0, q[3];
    for (int j = 0; j < 3; ++j) d += (p[j] - centre_[j]) * normal_[j];
    for (int j = 0; j < 3; ++j) q[j] = p[j] - 2 * d * normal_[j];
    std::copy_n(vertices_.data + 3 * losses::nearest_vertex(q, vertices_), 3, out);
  }

  const nn::CView<float> vertices_;
  const std::array<int32_t, kAnchors>& anchor_of_;
  double centre_[3], normal_[3];
};

struct Rows {
  float* contacts;           // [F, kAnchors]
  float* points;             // [F, kAnchors, 3]
  uint8_t* release = nullptr;  // [F] (ContactPlan::release), or null
  float* c(int64_t f) const { return contacts + f * kAnchors; }
  float* p(int64_t f) const { return points + f * kAnchors * 3; }
};

// Hand h's part of a row set from a grasp [kAnchors] and its points, or cleared.
void set_hand(const Rows& r, int64_t f, int h, const float* contacts, const float* points) {
  std::copy_n(contacts + h * kAnchorsPerHand, kAnchorsPerHand, r.c(f) + h * kAnchorsPerHand);
  std::copy_n(points + h * kAnchorsPerHand * 3, kAnchorsPerHand * 3, r.p(f) + h * kAnchorsPerHand * 3);
}

// The hand-over: hand `from` holds until the overlap, both over it, then the other. Hand A holds
// with its latest grasp (carried forward where the plan left it out), B with its mirror image; the
// plan's own frames stay before the overlap when A is `from`. A hand that does not hold a frame is
// released there (the release term keeps it clear of the object).
bool pass_over(const Rows& r, const Mirror& mirror, int a, int from, int64_t first, int64_t frames,
               int64_t pass_at, const std::vector<uint8_t>& off_table) {
  const int b = 1 - a;
  std::vector<float> contacts(kAnchors, 0.f), points(kAnchors * 3, 0.f);  // A's latest grasp, in A's rows
  const Rows latest{contacts.data(), points.data()};  // one row
  const std::vector<float> none(kAnchors * 3, 0.f);
  bool changed = false;
  for (int64_t f = first; f < frames; ++f) {
    if (hand_labels(r.c(f), a) > 0) set_hand(latest, 0, a, r.c(f), r.p(f));
    const bool before = f < pass_at - kPassOverlap, after = f >= pass_at + kPassOverlap;
    if (before && from == a) continue;
    if (!off_table[size_t(f)] && hand_labels(r.c(f), a) + hand_labels(r.c(f), b) == 0) continue;
    const bool a_holds = before ? from == a : after ? from != a : true;
    const bool b_holds = before ? from != a : after ? from == a : true;
    if (b_holds) {
      mirror.copy(contacts.data(), points.data(), a, r.c(f), r.p(f));
    } else {
      set_hand(r, f, b, none.data(), none.data());
      r.release[f] |= losses::release_hand(b);
    }
    set_hand(r, f, a, a_holds ? contacts.data() : none.data(), a_holds ? points.data() : none.data());
    if (!a_holds) r.release[f] |= losses::release_hand(a);
    changed = true;
  }
  return changed;
}

// The named hand holds alone: where the other hand has labels, the named one takes their mirror image
// (keeping its own where it has some) and the other is cleared and released.
bool hold_named(const Rows& r, const Mirror& mirror, int named, int64_t first, int64_t frames) {
  const int other = 1 - named;
  const std::vector<float> none(kAnchors * 3, 0.f);
  bool changed = false;
  for (int64_t f = first; f < frames; ++f) {
    if (hand_labels(r.c(f), other) == 0) continue;
    if (hand_labels(r.c(f), named) == 0) mirror.copy(r.c(f), r.p(f), other, r.c(f), r.p(f));
    set_hand(r, f, other, none.data(), none.data());
    r.release[f] |= losses::release_hand(other);
    changed = true;
  }
  return changed;
}

}  // namespace

std::array<int32_t, kAnchors> mirror_anchors(const body::BodyModel& body) {
  std::array<int32_t, kAnchors> out{};
  auto at = [&](int32_t i) { return body.rest_vertices.data() + 3 * body.anchors[size_t(i)]; };
  for (int32_t i = 0; i < kAnchors; ++i) {
    const float* v = at(i);
    const int32_t other = i < kAnchorsPerHand ? kAnchorsPerHand : 0;
    double best = std::numeric_limits<double>::infinity();
    for (int32_t j = other; j < other + kAnchorsPerHand; ++j) {
      const float* w = at(j);
      const double dx = w[0] + v[0], dy = w[1] - v[1], dz = w[2] - v[2];
      if (const double e = dx * dx + dy * dy + dz * dz; e < best) best = e, out[size_t(i)] = j;
    }
  }
  return out;
}

std::vector<uint8_t> add_second_hand(ContactPlan& plan, int64_t prefix_frames, const SecondHand& how,
                                     const LossScene& scene) {
  const int64_t B = plan.batch, F = plan.frames;
  std::vector<uint8_t> out(size_t(B), 0);
  if (how.hands == Hands::AsPlanned) return out;
  HOI_CHECK(how.hands != Hands::Pass || (how.pass_at > prefix_frames && how.pass_at < F),
            "second hand: the hand-over frame ", how.pass_at, " is outside (", prefix_frames, ", ", F, ")");
  HOI_CHECK(how.hands != Hands::Named || how.named == 0 || how.named == 1, "second hand: no named hand (", how.named,
            ")");
  const std::array<int32_t, kAnchors> anchor_of = mirror_anchors(scene.body);
  for (int64_t b = 0; b < B; ++b) {
    const Rows r{plan.contacts.data() + b * F * kAnchors, plan.local_points.data() + b * F * kAnchors * 3};
    // A: the hand with more labels (before the hand-over, for a pass).
    const int64_t until = how.hands == Hands::Pass ? how.pass_at : F;
    int64_t count[2] = {0, 0}, first = -1;
    for (int64_t f = prefix_frames; f < until; ++f)
      for (int h = 0; h < 2; ++h)
        if (const int64_t n = hand_labels(r.c(f), h); n > 0) count[h] += n, first = first < 0 ? f : first;
    if (first < 0) continue;
    const int a = count[1] > count[0] ? 1 : 0;
    const int64_t labelled = first;  // the first generated frame with a label of either hand
    for (int64_t f = first; f < F && hand_labels(r.c(f), a) == 0; ++f) first = f + 1;
    const Mirror mirror(scene, anchor_of, plan.object_rot.data() + (b * F + first) * 9, how.right);
    if (how.hands == Hands::Both) {
      for (int64_t f = first; f < F; ++f) {
        if (hand_labels(r.c(f), a) == 0 || hand_labels(r.c(f), 1 - a) > 0) continue;
        mirror.copy(r.c(f), r.p(f), a, r.c(f), r.p(f));
        out[size_t(b)] = 1;
      }
      continue;
    }
    if (how.hands == Hands::Named && count[1 - how.named] == 0) continue;  // the named hand alone already
    if (plan.release.empty()) plan.release.assign(size_t(B * F), 0);
    const Rows rr{r.contacts, r.points, plan.release.data() + b * F};
    if (how.hands == Hands::Named) {
      out[size_t(b)] = hold_named(rr, mirror, how.named, labelled, F);
      continue;
    }
    std::vector<uint8_t> off_table(size_t(F), 0);
    for (int64_t f = 0; f < F; ++f)
      off_table[size_t(f)] = !scene.table.at_table_height(scene.object_template, plan.object_rot.data() + (b * F + f) * 9,
                                                          plan.object_trans.data() + (b * F + f) * 3);
    out[size_t(b)] = pass_over(rr, mirror, a, how.named < 0 ? a : how.named, first, F, how.pass_at, off_table);
  }
  return out;
}

}  // namespace hoidini::dno
