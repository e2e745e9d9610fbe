// The per-frame features the action classifier reads (eval/action_classifier.h), from a motion in the
// world: every joint, the object's pose, the object relative to the head and to each wrist, and the
// velocities of the object and the wrists, all in the person's frame at the first frame (origin the
// pelvis's floor point, x to the right, y forward: the hips decide it; z the world's up, heights
// kept), so that a motion and its turned or shifted copy read the same. Metres, metres per second.
#pragma once

#include <cstdint>
#include <vector>

namespace hoidini::eval {

// 52 x 3 joints, object position 3 and rotation 6 (the first two rows of R), object - head and
// object - each wrist 9, object and wrist velocities 9.
inline constexpr int64_t kActionFeatures = 183;

// joints [F, 52, 3], object_rot [F, 3, 3] (v_world = R v + t), object_trans [F, 3] -> [F, 183].
// Throws Error when F < 2 or the hips coincide at the first frame.
std::vector<float> action_features(const float* joints, const float* object_rot, const float* object_trans,
                                   int64_t frames, double fps);

}  // namespace hoidini::eval
