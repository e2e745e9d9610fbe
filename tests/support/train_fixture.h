// Small interaction datasets for the trainer's tests: simple, learnable motions of the built-in body
// with library objects (a turning, swaying body whose right arm swings; the object either carried
// by the right hand or resting in front of the body), and a dataset sequence from the
// representation tests' random motion.
#pragma once

#include <cstdint>
#include <string>

#include "body/body_model.h"
#include "data/sequence.h"
#include "support/motion_fixture.h"

namespace hoidini::test {

// One sequence of `frames` frames at 20 fps; `carry` chooses the action (carry or point at). The
// legs stay straight unless `knee` > 0: then both knees bend between 0 and `knee` radians.
data::Sequence simple_sequence(const body::BodyModel& body, const std::string& id, const std::string& object,
                               bool carry, int64_t frames, uint64_t seed, double knee = 0);

// A dataset in dir (replaced): n_train train and n_val val sequences over the mug, bottle and box.
void make_train_dataset(const std::string& dir, int n_train, int n_val, int64_t frames, uint64_t seed,
                        double knee = 0);

// The random motion as a dataset sequence (rotations to axis-angle, float).
data::Sequence sequence_from_motion(const MotionFixture& m, const std::string& id);

}  // namespace hoidini::test
