// The diversity of generated motions (`hoidini eval`'s column): the mean distance between the joints
// of two motions of one prompt and start, over their generated frames.
#pragma once

#include <cstdint>

namespace hoidini::eval {

// The mean distance (m) of the joints [F, 52, 3] of two motions of F frames over frames [first, F).
double motion_distance(const float* joints_a, const float* joints_b, int64_t frames, int64_t first);

}  // namespace hoidini::eval
