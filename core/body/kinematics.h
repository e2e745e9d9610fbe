// Forward kinematics of the 52-joint SMPL-X tree (skeleton.h) for F frames, and its backward.
//
// Every local rest rotation is the identity (body_model.h), so joint j sits at
//   G_j = G_parent(j) L_j,   p_j = p_parent(j) + G_parent(j) (J_j - J_parent(j)),
// with the root G_0 = L_0 and p_0 = the root translation, which is the pelvis WORLD position
// (spec 1, "trans := pelvis"), not SMPL-X's transl parameter.
#pragma once

#include <array>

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

// A rest point c (m) carried rigidly by a bone: e = J + G (c - J_rest), from the bone's posed joint
// [3] and global rotation [9] (forward kinematics' outputs for that joint) and its rest joint [3].
template <class T>
std::array<double, 3> pose_on_bone(const std::array<double, 3>& c, const T* joint, const T* grot,
                                   const float* rest) {
  std::array<double, 3> e;
  for (int i = 0; i < 3; ++i) {
    e[i] = double(joint[i]);
    for (int j = 0; j < 3; ++j) e[i] += double(grot[3 * i + j]) * (c[j] - double(rest[j]));
  }
  return e;
}
// Adds g (the gradient to the posed point) to the bone's joint and rotation (either may be null).
template <class T>
void pose_on_bone_backward(const std::array<double, 3>& g, const std::array<double, 3>& c, const float* rest,
                           T* d_joint, T* d_grot) {
  for (int i = 0; i < 3; ++i) {
    if (d_joint) d_joint[i] += T(g[i]);
    if (d_grot)
      for (int j = 0; j < 3; ++j) d_grot[3 * i + j] += T(g[i] * (c[j] - double(rest[j])));
  }
}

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
