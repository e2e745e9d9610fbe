// The SMPL-X 52-joint skeleton of spec 2.2: SMPL-X joints 0-21 and 25-54 (jaw and eyes dropped),
// with the SMPL-X kinematic tree (the collars' parent is spine3, not the neck).
#pragma once

#include <array>
#include <string_view>

namespace hoidini::body {

inline constexpr int kJoints = 52;
inline constexpr int kHandJoints = 15;        // per hand: index, middle, pinky, ring, thumb x 3
inline constexpr int kLeftHandFirstJoint = 22;
inline constexpr int kRightHandFirstJoint = 37;
inline constexpr int kAnchorsPerHand = 30;
inline constexpr int kAnchors = 60;           // left hand's 30 first
inline constexpr int kLeftWrist = 20, kRightWrist = 21, kLeftFoot = 10, kRightFoot = 11, kHead = 15;
inline constexpr int kLeftAnkle = 7, kRightAnkle = 8;
inline constexpr int kSpine1 = 3, kSpine2 = 6, kSpine3 = 9, kNeck = 12;

// Parent of each joint (-1 for the pelvis); parents precede children.
inline constexpr std::array<int, kJoints> kParents = {
    -1, 0,  0,  0,  1,  2,  3,  4,  5,  6,  7,  8,  9,  9,  9,  12, 13, 14, 16, 17, 18, 19, 20, 22, 23, 20,
    25, 26, 20, 28, 29, 20, 31, 32, 20, 34, 35, 21, 37, 38, 21, 40, 41, 21, 43, 44, 21, 46, 47, 21, 49, 50};

inline constexpr std::array<std::string_view, kJoints> kJointNames = {
    "pelvis",         "left_hip",       "right_hip",      "spine1",          "left_knee",       "right_knee",
    "spine2",         "left_ankle",     "right_ankle",    "spine3",          "left_foot",       "right_foot",
    "neck",           "left_collar",    "right_collar",   "head",            "left_shoulder",   "right_shoulder",
    "left_elbow",     "right_elbow",    "left_wrist",     "right_wrist",     "left_index1",     "left_index2",
    "left_index3",    "left_middle1",   "left_middle2",   "left_middle3",    "left_pinky1",     "left_pinky2",
    "left_pinky3",    "left_ring1",     "left_ring2",     "left_ring3",      "left_thumb1",     "left_thumb2",
    "left_thumb3",    "right_index1",   "right_index2",   "right_index3",    "right_middle1",   "right_middle2",
    "right_middle3",  "right_pinky1",   "right_pinky2",   "right_pinky3",    "right_ring1",     "right_ring2",
    "right_ring3",    "right_thumb1",   "right_thumb2",   "right_thumb3"};

}  // namespace hoidini::body
