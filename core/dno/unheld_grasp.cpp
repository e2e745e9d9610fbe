#include "dno/unheld_grasp.h"

#include <algorithm>

#include "body/skeleton.h"
#include "nn/check.h"

namespace hoidini::dno {

namespace {

using body::kAnchors;

int64_t labels(const ContactPlan& plan, int64_t row) { return labels_on(plan.contacts.data() + row * kAnchors, kAnchors); }

}  // namespace

std::vector<uint8_t> grasp_unheld(ContactPlan& plan, int64_t prefix_frames, const ContactPlan& donor,
                                  const LossScene& scene) {
  const int64_t B = plan.batch, F = plan.frames;
  HOI_CHECK(donor.batch == B && donor.frames == F, "unheld grasp: the donor plan is ", donor.batch, " x ",
            donor.frames, ", not ", B, " x ", F);
  std::vector<uint8_t> out(size_t(B), 0);
  for (int64_t b = 0; b < B; ++b) {
    int64_t best = -1, most = 0;
    bool held = false;
    for (int64_t f = prefix_frames; f < F; ++f) {
      held = held || labels(plan, b * F + f) > 0;
      if (const int64_t n = labels(donor, b * F + f); n > most) most = n, best = b * F + f;
    }
    if (held || best < 0) continue;
    for (int64_t f = prefix_frames; f < F; ++f) {
      const int64_t row = b * F + f;
      if (scene.table.at_table_height(scene.object_template, plan.object_rot.data() + row * 9,
                                      plan.object_trans.data() + row * 3))
        continue;
      std::copy_n(donor.contacts.begin() + best * kAnchors, kAnchors, plan.contacts.begin() + row * kAnchors);
      std::copy_n(donor.local_points.begin() + best * kAnchors * 3, kAnchors * 3,
                  plan.local_points.begin() + row * kAnchors * 3);
      out[size_t(b)] = 1;
    }
  }
  return out;
}

}  // namespace hoidini::dno
