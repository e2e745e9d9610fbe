#include "dno/contact_hold.h"

#include <algorithm>
#include <vector>

#include "losses/contact.h"

namespace hoidini::dno {

int64_t hold_lifted_frames(ContactPlan& plan, int64_t first_frame, const geometry::Mesh& object,
                           const geometry::Table& table) {
  const int64_t B = plan.batch, F = plan.frames, A = body::kAnchors;
  HOI_CHECK(first_frame >= 0 && first_frame <= F, "contact hold: first frame ", first_frame, " outside [0, ",
            F, "]");
  int64_t filled = 0;
  for (int64_t b = 0; b < B; ++b) {
    const int64_t row0 = b * F;
    std::vector<int64_t> held;  // frames with an active anchor, ascending
    for (int64_t f = 0; f < F; ++f) {
      const float* c = plan.contacts.data() + (row0 + f) * A;
      if (std::any_of(c, c + A, [](float v) { return v > float(losses::kContactThreshold); }))
        held.push_back(f);
    }
    if (held.empty()) continue;
    for (int64_t f = first_frame; f < F; ++f) {
      const int64_t row = row0 + f;
      if (std::binary_search(held.begin(), held.end(), f)) continue;
      if (!plan.release.empty() && plan.release[size_t(row)] == losses::kReleaseBoth) continue;  // let go there
      if (table.at_table_height(object, plan.object_rot.data() + 9 * row, plan.object_trans.data() + 3 * row))
        continue;
      // The nearest held frame: the last one before f when there is no later one or it is as near.
      const auto next = std::lower_bound(held.begin(), held.end(), f);
      const bool earlier = next == held.end() || (next != held.begin() && f - *(next - 1) <= *next - f);
      const int64_t from = row0 + (earlier ? *(next - 1) : *next);
      std::copy_n(plan.contacts.begin() + from * A, A, plan.contacts.begin() + row * A);
      std::copy_n(plan.local_points.begin() + from * A * 3, A * 3, plan.local_points.begin() + row * A * 3);
      ++filled;
    }
  }
  return filled;
}

}  // namespace hoidini::dno
