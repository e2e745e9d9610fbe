#include "dno/contact_hold.h"

#include <algorithm>
#include <vector>

#include "losses/contact.h"

namespace hoidini::dno {

namespace {

constexpr int64_t A = body::kAnchors, H = body::kAnchorsPerHand;

// Hand h's active anchors at plan row `row`.
int64_t hand_anchors(const ContactPlan& plan, int64_t row, int h) {
  const float* c = plan.contacts.data() + row * A + h * H;
  return std::count_if(c, c + H, [](float v) { return v > float(losses::kContactThreshold); });
}

// The nearest of the ascending frames `of` to f: the one before f when there is none after it or it is
// as near.
int64_t nearest(const std::vector<int64_t>& of, int64_t f) {
  const auto next = std::lower_bound(of.begin(), of.end(), f);
  const bool earlier = next == of.end() || (next != of.begin() && f - *(next - 1) <= *next - f);
  return earlier ? *(next - 1) : *next;
}

// Hand h's labels and points at row `to` become those of row `from`.
void copy_grasp(ContactPlan& plan, int64_t from, int64_t to, int h) {
  const int64_t a0 = h * H;
  std::copy_n(plan.contacts.begin() + from * A + a0, H, plan.contacts.begin() + to * A + a0);
  std::copy_n(plan.local_points.begin() + (from * A + a0) * 3, H * 3,
              plan.local_points.begin() + (to * A + a0) * 3);
}

bool released(const ContactPlan& plan, int64_t row, uint8_t bits) {
  return !plan.release.empty() && (plan.release[size_t(row)] & bits) == bits;
}

// Lifted frames of sample b without an active anchor take the nearest held frame's grasp, for each
// hand the plan does not release there.
int64_t fill_gaps(ContactPlan& plan, int64_t b, int64_t first_frame, const std::vector<bool>& lifted) {
  const int64_t F = plan.frames, row0 = b * F;
  std::vector<int64_t> held;  // frames with an active anchor, ascending
  for (int64_t f = 0; f < F; ++f)
    if (hand_anchors(plan, row0 + f, 0) + hand_anchors(plan, row0 + f, 1) > 0) held.push_back(f);
  if (held.empty()) return 0;
  int64_t filled = 0;
  for (int64_t f = first_frame; f < F; ++f) {
    const int64_t row = row0 + f;
    if (!lifted[size_t(row)] || std::binary_search(held.begin(), held.end(), f)) continue;
    if (released(plan, row, losses::kReleaseBoth)) continue;  // let go there
    for (int h = 0; h < 2; ++h)
      if (!released(plan, row, losses::release_hand(h))) copy_grasp(plan, row0 + nearest(held, f), row, h);
    ++filled;
  }
  return filled;
}

// In each run of lifted frames that hand h of sample b holds, a frame with fewer than half the run's
// fullest grasp takes that hand's grasp from the nearest frame of the run that has at least half.
int64_t fill_thin_grasps(ContactPlan& plan, int64_t b, int h, int64_t first_frame,
                         const std::vector<bool>& lifted) {
  const int64_t F = plan.frames, row0 = b * F;
  std::vector<int64_t> n(size_t(F), 0);  // hand h's anchors where it holds the lifted object, else 0
  for (int64_t f = 0; f < F; ++f)
    if (lifted[size_t(row0 + f)] && !released(plan, row0 + f, losses::release_hand(h)))
      n[size_t(f)] = hand_anchors(plan, row0 + f, h);
  int64_t filled = 0;
  for (int64_t f = 0, e = 0; f < F; f = std::max(e, f + 1)) {
    for (e = f; e < F && n[size_t(e)] > 0; ++e) {
    }
    if (e == f) continue;  // [f, e) is a run
    const int64_t full = *std::max_element(n.begin() + f, n.begin() + e);
    std::vector<int64_t> firm;
    for (int64_t g = f; g < e; ++g)
      if (2 * n[size_t(g)] >= full) firm.push_back(g);
    for (int64_t g = std::max(f, first_frame); g < e; ++g)
      if (2 * n[size_t(g)] < full) copy_grasp(plan, row0 + nearest(firm, g), row0 + g, h), ++filled;
  }
  return filled;
}

}  // namespace

int64_t hold_lifted_frames(ContactPlan& plan, int64_t first_frame, const geometry::Mesh& object,
                           const geometry::Table& table) {
  const int64_t B = plan.batch, F = plan.frames;
  HOI_CHECK(first_frame >= 0 && first_frame <= F, "contact hold: first frame ", first_frame, " outside [0, ",
            F, "]");
  std::vector<bool> lifted(size_t(B * F));
  for (int64_t row = 0; row < B * F; ++row)
    lifted[size_t(row)] =
        !table.at_table_height(object, plan.object_rot.data() + 9 * row, plan.object_trans.data() + 3 * row);
  int64_t filled = 0;
  for (int64_t b = 0; b < B; ++b) {
    filled += fill_gaps(plan, b, first_frame, lifted);
    for (int h = 0; h < 2; ++h) filled += fill_thin_grasps(plan, b, h, first_frame, lifted);
  }
  return filled;
}

}  // namespace hoidini::dno
