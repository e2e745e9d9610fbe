// Ours (phase 2; phase 3 records it but moves only arms and fingers; docs/decisions.md "The cup at the
// mouth"): where the prompt asks to drink, the body brings its mouth to the rim. Phase 1 puts the
// object's near rim 1 cm in front of the mouth of the START pose (api/prompt_goals.h); phase 2 then
// moves the body with the plan's object fixed, and nothing kept the head where the cup is: 6 of 7
// drinks ended 4-23 cm from the mouth.
//
// Per sample, over the frames f of `on` (the sip), the distance beyond `slack` from the mouth m_f to
// its place p_f, averaged (m, the contact term's scale):
//
//   mouth = (1 / |on|) sum over f of max(0, |m_f - p_f| - slack),
//
// m_f = J_f + G_f (mouth_rest - J_rest) carried rigidly by the head joint (body/face.h), p_f the
// object-frame point `place` (where the goals put the mouth: 1 cm toward the person from the near
// rim) posed by the plan's rot [B, F, 3, 3] and trans [B, F, 3] (no gradient to them). The gradient
// reaches the head joint's position and global rotation. 0 without frames in `on`.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "body/skeleton.h"
#include "losses/common.h"

namespace hoidini::losses {

// The joints that bring the mouth to its place in DNO: the spine's, the neck's and the head's local
// rotations. Through the root's translation and rotation the pull slid the planted feet (5.8-6.1 cm
// on "sip the soda"; docs/decisions.md "The cup at the mouth").
inline constexpr std::array<int, 5> kMouthBendJoints = {body::kSpine1, body::kSpine2, body::kSpine3,
                                                        body::kNeck, body::kHead};

// The mouth may be this far from its place before the term pulls (m); the drink check asks 4 cm.
inline constexpr double kMouthSlack = 0.01;

// joints [B, F, 52, 3], grot [B, F, 52, 9] (forward kinematics), rest_joints [52, 3], mouth_rest and
// place (m, the body's and the object's rest frames), on [F] (nonzero: a sip frame). Writes loss [B]
// (the value) and adds grad_scale times its gradient to d_joints and d_grot (each may be empty).
template <class T>
void mouth_to_rim(View<T> loss, View<T> d_joints, View<T> d_grot, CView<T> joints, CView<T> grot,
                  CView<float> rest_joints, const std::array<double, 3>& mouth_rest, CView<T> rot,
                  CView<T> trans, const std::array<double, 3>& place, const std::vector<uint8_t>& on,
                  double slack, T grad_scale);

// The gradient to the bones d_joints [F, 52, 3] and d_grot [F, 52, 9] (of mouth_to_rim) taken back
// through forward kinematics (local_rot [F, 52, 3, 3], global_rot its forward's) to the local
// rotations of kMouthBendJoints only, added to d_local_rot [F, 52, 3, 3]: the gradient with the root
// and every other joint held where they are (constants of the backward, as losses/common.h's masks).
template <class T>
void mouth_bend_backward(View<T> d_local_rot, CView<T> d_joints, CView<T> d_grot, CView<T> local_rot,
                         CView<T> global_rot, CView<float> rest_joints);

}  // namespace hoidini::losses
