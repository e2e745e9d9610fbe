#include "dno/object_rest.h"

#include <algorithm>
#include <cmath>
#include <functional>

#include "body/skeleton.h"
#include "body/rotations.h"
#include "repr/features.h"

namespace hoidini::dno {

namespace {

constexpr int64_t D = repr::kFeatureDim;

// r = a * b (row-major 3x3).
void mul(float* r, const float* a, const float* b) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[3 * i + j] = a[3 * i] * b[j] + a[3 * i + 1] * b[3 + j] + a[3 * i + 2] * b[6 + j];
}

// r = a * b^T.
void mul_t(float* r, const float* a, const float* b) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) r[3 * i + j] = a[3 * i] * b[3 * j] + a[3 * i + 1] * b[3 * j + 1] + a[3 * i + 2] * b[3 * j + 2];
}

// The rotation d scaled to a fraction s of its angle.
void scaled(float* out, const float* d, double s) {
  double r[9], aa[3];
  for (int i = 0; i < 9; ++i) r[i] = d[i];
  body::matrix_to_axis_angle<double>(aa, r);
  for (double& a : aa) a *= s;
  body::axis_angle_to_matrix<double>(r, aa);
  for (int i = 0; i < 9; ++i) out[i] = float(r[i]);
}

struct SamplePlan {
  float* rot;              // [F, 9]
  float* trans;            // [F, 3]
  float* contacts;         // [F, kAnchors], or null
  float* local_points;     // [F, kAnchors, 3], or null
  const uint8_t* release;  // [F], or null: ContactPlan::release
};

SamplePlan sample_of(ContactPlan& plan, int64_t b) {
  const int64_t F = plan.frames, A = body::kAnchors;
  return {plan.object_rot.data() + b * F * 9, plan.object_trans.data() + b * F * 3,
          plan.contacts.data() + b * F * A, plan.local_points.data() + b * F * A * 3,
          plan.release.empty() ? nullptr : plan.release.data() + b * F};
}

// The rigid offset that takes the pose (rot, trans) to (to_rot, to_trans).
struct Offset {
  float rot[9], trans[3];
};
Offset offset_to(const float* to_rot, const float* to_trans, const float* rot, const float* trans) {
  Offset o;
  mul_t(o.rot, to_rot, rot);
  for (int k = 0; k < 3; ++k) o.trans[k] = to_trans[k] - trans[k];
  return o;
}

// Frame f moved by the fraction w of the offset (its rotation's angle scaled by w).
void apply_offset(const SamplePlan& p, int64_t f, const Offset& o, double w) {
  float part[9], rot[9];
  scaled(part, o.rot, w);
  mul(rot, part, p.rot + 9 * f);
  std::copy_n(rot, 9, p.rot + 9 * f);
  for (int k = 0; k < 3; ++k) p.trans[3 * f + k] += float(w * o.trans[k]);
}

// Frames [from, to) take the pose (rot, trans).
void hold_pose(const SamplePlan& p, int64_t from, int64_t to, const float* rot, const float* trans, uint8_t* changed) {
  for (int64_t f = from; f < to; ++f) {
    std::copy_n(rot, 9, p.rot + 9 * f);
    std::copy_n(trans, 3, p.trans + 3 * f);
    changed[f] = 1;
  }
}

// The height of the object's lowest vertex over the table's top plane at frame f (negative: sunk).
double clearance(const geometry::Mesh& m, const SamplePlan& p, int64_t f, const geometry::Table& table) {
  double lowest = 1e30;
  for (int64_t v = 0; v < m.num_vertices(); ++v)
    lowest = std::min(lowest, table.signed_height(geometry::posed_point(p.rot + 9 * f, p.trans + 3 * f, m.vertex(v))));
  return lowest;
}

bool labelled(const SamplePlan& p, int64_t f) {
  return labels_on(p.contacts + f * body::kAnchors, body::kAnchors) > 0;
}

// Where the hand first takes the object, from `moved` (its first frame, -1: never): never in the
// first kReachFrames after the start (their labels go), and the first labelled frame's grasp is
// carried back to a lift that comes before it.
int64_t first_grasp(const SamplePlan& p, int64_t C, int64_t F, const std::function<bool(int64_t)>& moved) {
  const int64_t reach = std::min(F, C + kReachFrames);
  for (int64_t f = C; f < reach; ++f) std::fill_n(p.contacts + f * body::kAnchors, body::kAnchors, 0.0f);
  int64_t first = -1;
  for (int64_t f = reach; f < F && first < 0; ++f)
    if (moved(f)) first = f;
  if (first < 0) return -1;
  int64_t label = first;
  while (label < F && !labelled(p, label)) ++label;
  for (int64_t f = first; f < label && label < F; ++f) {
    if (p.release && p.release[f] == losses::kReleaseBoth) break;
    std::copy_n(p.contacts + label * body::kAnchors, body::kAnchors, p.contacts + f * body::kAnchors);
    std::copy_n(p.local_points + label * body::kAnchors * 3, body::kAnchors * 3, p.local_points + f * body::kAnchors * 3);
  }
  return first;
}

void rest_sample(SamplePlan p, int64_t C, int64_t F, const geometry::Mesh& m, const geometry::Table& table,
                 int64_t blend, uint8_t* changed) {
  // Moved by the hand: lifted off the top, or with a contact on (a slide along the top); never
  // where the plan releases it.
  const std::function<bool(int64_t)> moved = [&](int64_t f) {
    if (p.release && p.release[f] == losses::kReleaseBoth) return false;
    return labelled(p, f) || !table.at_table_height(m, p.rot + 9 * f, p.trans + 3 * f);
  };
  const int64_t first = first_grasp(p, C, F, moved);
  int64_t last = -1;
  for (int64_t f = std::max<int64_t>(C, first); first >= 0 && f < F; ++f)
    if (moved(f)) last = f;
  const float* r0 = p.rot + 9 * (C - 1);
  const float* t0 = p.trans + 3 * (C - 1);
  // Never moved: it rests throughout; else until the hand has held it kGraspFrames.
  const int64_t until = first < 0 ? F : std::min(F, first + kGraspFrames);
  if (until > C) {
    // The offset at the last resting frame, faded over the blend.
    const Offset d = offset_to(r0, t0, p.rot + 9 * (until - 1), p.trans + 3 * (until - 1));
    hold_pose(p, C, until, r0, t0, changed);
    for (int64_t f = until; f < std::min(F, until + blend); ++f) {
      apply_offset(p, f, d, 1 - double(f - until + 1) / double(blend + 1));
      changed[f] = 1;
    }
  }
  if (first < 0) return;
  // Back at table height and released after the last such frame: it stays as it landed, on the top.
  // Let go of by the plan's release, it lands on the top from wherever it was.
  const int64_t landed = last + 1;
  if (landed >= F) return;
  const double above = clearance(m, p, landed, table);
  if (above < 0 || (p.release && p.release[landed] == losses::kReleaseBoth && above > 0))
    p.trans[3 * landed + 2] -= float(above / table.normal()[2]), changed[landed] = 1;
  hold_pose(p, landed + 1, F, p.rot + 9 * landed, p.trans + 3 * landed, changed);
}

// The largest distance any vertex of the object moves between frames a and b of p (m).
double motion_between(const geometry::Mesh& m, const SamplePlan& p, int64_t a, int64_t b) {
  double most = 0;
  for (int64_t v = 0; v < m.num_vertices(); ++v) {
    const geometry::Vec3d x = geometry::posed_point(p.rot + 9 * a, p.trans + 3 * a, m.vertex(v));
    const geometry::Vec3d y = geometry::posed_point(p.rot + 9 * b, p.trans + 3 * b, m.vertex(v));
    most = std::max(most, std::hypot(x[0] - y[0], x[1] - y[1], x[2] - y[2]));
  }
  return most;
}

// carry_to_release for one sample's plan.
void carry_sample(const SamplePlan& p, int64_t first_frame, int64_t from, const geometry::Mesh& m,
                  const geometry::Table& table, uint8_t* changed) {
  int64_t last = -1;
  for (int64_t f = first_frame; f < from; ++f)
    if (labelled(p, f)) last = f;
  if (last < 0) return;
  bool moves = false;
  for (int64_t f = last + 1; f < from && !moves; ++f) moves = motion_between(m, p, last, f) > kCarryMotion;
  if (!moves) return;
  constexpr int64_t A = body::kAnchors, H = body::kAnchorsPerHand;
  for (int64_t f = last + 1; f < from; ++f) {
    std::copy_n(p.contacts + last * A, A, p.contacts + f * A);
    std::copy_n(p.local_points + last * A * 3, A * 3, p.local_points + f * A * 3);
    for (int h = 0; h < 2; ++h)
      if (p.release && (p.release[f] & losses::release_hand(h)))
        std::fill_n(p.contacts + f * A + h * H, H, 0.0f);
    const double above = clearance(m, p, f, table);
    if (above < 0 && table.at_table_height(m, p.rot + 9 * f, p.trans + 3 * f))
      p.trans[3 * f + 2] -= float(above / table.normal()[2]), changed[f] = 1;
  }
}

// Frames [s, until) of p take frame s's pose moved onto the top, the offset faded in over the blend
// frames before s and, when until < F, out over the blend frames from until.
void hold_on_top(const SamplePlan& p, int64_t F, int64_t s, int64_t until, const geometry::Mesh& m,
                 const geometry::Table& table, int64_t blend, uint8_t* changed) {
  float rot[9], t[3];
  std::copy_n(p.rot + 9 * s, 9, rot);
  std::copy_n(p.trans + 3 * s, 3, t);
  t[2] -= float(clearance(m, p, s, table) / table.normal()[2]);
  const Offset in = offset_to(rot, t, p.rot + 9 * s, p.trans + 3 * s);
  for (int64_t f = s - blend; f < s; ++f) {
    apply_offset(p, f, in, double(f - (s - blend) + 1) / double(blend + 1));
    changed[f] = 1;
  }
  if (until < F) {  // the offset from the plan's own pose at until - 1, faded out after it
    const Offset out = offset_to(rot, t, p.rot + 9 * (until - 1), p.trans + 3 * (until - 1));
    for (int64_t f = until; f < std::min(F, until + blend); ++f) {
      apply_offset(p, f, out, 1 - double(f - until + 1) / double(blend + 1));
      changed[f] = 1;
    }
  }
  hold_pose(p, s, until, rot, t, changed);
}

// hold_on_top for every sample of the plan, when the window and its blend before lie in
// [first_frame, F).
std::vector<uint8_t> rest_on_top(ContactPlan& plan, int64_t first_frame, int64_t s, int64_t until,
                                 const geometry::Mesh& object, const geometry::Table& table, int64_t blend) {
  const int64_t F = plan.frames;
  std::vector<uint8_t> changed(plan.batch * F, 0);
  if (s - blend < first_frame || s >= until || until > F) return changed;
  for (int64_t b = 0; b < plan.batch; ++b)
    hold_on_top(sample_of(plan, b), F, s, until, object, table, blend, changed.data() + b * F);
  return changed;
}

}  // namespace

std::vector<uint8_t> rest_object(ContactPlan& plan, int64_t prefix_frames, const geometry::Mesh& object,
                                 const geometry::Table& table, int64_t blend) {
  HOI_CHECK(prefix_frames >= 1 && prefix_frames <= plan.frames, "object rest: the start has ", prefix_frames,
            " of the plan's ", plan.frames, " frames");
  const int64_t F = plan.frames;
  std::vector<uint8_t> changed(plan.batch * F, 0);
  for (int64_t b = 0; b < plan.batch; ++b)
    rest_sample(sample_of(plan, b), prefix_frames, F, object, table, blend, changed.data() + b * F);
  return changed;
}

std::vector<uint8_t> carry_to_release(ContactPlan& plan, int64_t first_frame, int64_t from,
                                      const geometry::Mesh& object, const geometry::Table& table) {
  const int64_t F = plan.frames;
  HOI_CHECK(first_frame >= 0 && first_frame <= F, "carry to release: first frame ", first_frame,
            " outside [0, ", F, "]");
  std::vector<uint8_t> changed(plan.batch * F, 0);
  for (int64_t b = 0; b < plan.batch; ++b)
    carry_sample(sample_of(plan, b), first_frame, std::min(from, F), object, table, changed.data() + b * F);
  return changed;
}

std::vector<uint8_t> settle_object(ContactPlan& plan, int64_t first_frame, int64_t from,
                                   const geometry::Mesh& object, const geometry::Table& table,
                                   int64_t blend) {
  return rest_on_top(plan, first_frame, from - kSettleFrames, plan.frames, object, table, blend);
}

std::vector<uint8_t> rest_between(ContactPlan& plan, int64_t first_frame,
                                  const std::array<int64_t, 2>& frames, const geometry::Mesh& object,
                                  const geometry::Table& table, int64_t blend) {
  return rest_on_top(plan, first_frame, frames[0], frames[1], object, table, blend);
}

void write_plan_object(diffusion::Rollout<float>& r, const ContactPlan& plan, const std::vector<uint8_t>& changed,
                       const repr::Normalizer& normalizer, int64_t prefix_frames) {
  const int64_t F = r.frames;
  HOI_CHECK(plan.frames == F && plan.batch == r.batch, "object rest: the plan does not match the rollout");
  const std::vector<float>&mean = normalizer.mean(), &sd = normalizer.stddev();
  const auto put = [&](int64_t row, int64_t c, double v) { r.features[row * D + c] = float((v - mean[c]) / sd[c]); };
  for (int64_t b = 0; b < r.batch; ++b)
    for (int64_t f = prefix_frames; f < F; ++f) {  // the start stays as given
      const bool next = f + 1 < F && changed[b * F + f + 1];
      if (!changed[b * F + f] && !next) continue;
      const int64_t row = b * F + f;
      const float* rot = plan.object_rot.data() + row * 9;
      const float* t = plan.object_trans.data() + row * 3;
      for (int i = 0; i < 3; ++i) {  // the 6D of R^T (the reference's row convention)
        put(row, repr::kObjectRot6d.begin + i, rot[i * 3]);
        put(row, repr::kObjectRot6d.begin + 3 + i, rot[i * 3 + 1]);
        put(row, repr::kObjectTrans.begin + i, t[i]);
      }
      // The velocity feature leads into the next frame (the last frame repeats the one before).
      const int64_t v = f + 1 < F ? f : f - 1;
      for (int i = 0; i < 3; ++i)
        put(row, repr::kObjectVel.begin + i,
            double(plan.object_trans[(b * F + v + 1) * 3 + i]) - plan.object_trans[(b * F + v) * 3 + i]);
    }
}

}  // namespace hoidini::dno
