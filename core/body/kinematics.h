// Forward kinematics of the 52-joint SMPL-X tree (skeleton.h) for F frames, and its backward.
//
// Every local rest rotation is the identity (body_model.h), so joint j sits at
//   G_j = G_parent(j) L_j,   p_j = p_parent(j) + G_parent(j) (J_j - J_parent(j)),
// with the root G_0 = L_0 and p_0 = the root translation, which is the pelvis WORLD position
// (spec 1, "trans := pelvis"), not SMPL-X's transl parameter.
#pragma once

#include "nn/tensor.h"

namespace hoidini::body {

using nn::CView;
using nn::View;

// local_rot [F, 52, 3, 3], root_trans [F, 3], rest_joints [52, 3] (BodyModel::rest_joints)
//   -> global_rot [F, 52, 3, 3], joints [F, 52, 3] (world positions).
template <class T>
void forward_kinematics(View<T> global_rot, View<T> joints, CView<T> local_rot, CView<T> root_trans,
                        CView<float> rest_joints);

// Gradients of the two outputs (either may be empty when the loss does not depend on it) to
// d_local_rot [F, 52, 3, 3] (written, or added to when accumulate) and d_root_trans [F, 3] (written;
// may be empty). Needs the forward's inputs and its global_rot output.
template <class T>
void forward_kinematics_backward(View<T> d_local_rot, View<T> d_root_trans, CView<T> d_global_rot,
                                 CView<T> d_joints, CView<T> local_rot, CView<T> global_rot,
                                 CView<float> rest_joints, bool accumulate = false);

// The axis-angle pose of spec 2.2 (52 x 3 values per frame: global_orient, body, left hand, right
// hand), pose [F, 156] or [F, 52, 3], <-> local rotation matrices [F, 52, 3, 3], through
// axis_angle_to_matrix / matrix_to_axis_angle (rotations.h).
template <class T>
void pose_to_local_rotations(View<T> local_rot, CView<T> pose);
template <class T>
void pose_to_local_rotations_backward(View<T> d_pose, CView<T> d_local_rot, CView<T> pose);
template <class T>
void local_rotations_to_pose(View<T> pose, CView<T> local_rot);
template <class T>
void local_rotations_to_pose_backward(View<T> d_local_rot, CView<T> d_pose, CView<T> local_rot);

}  // namespace hoidini::body
