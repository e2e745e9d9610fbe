// Lifted frames keep a grasp (phase 3, ours; docs/dno.md "Grasp refinement").
//
// An object off the table is held by a hand, but the embedded model's contact labels often begin
// after the object has left the table or end before it is back. Phase 2 then pulls no hand to those
// frames, phase 3 moves the arm freely there, and the hand drifts off the object: the eval's
// floating is spent almost entirely in such frames (docs/results.md). The hold gives every
// generated frame whose planned object is lifted (geometry::Table::at_table_height false) and which
// has no active anchor the contact values and local points of the nearest frame that has one
// (earlier on ties): the grasp, in the object's own frame, carries over the gap. Then, per hand, in
// each run of lifted frames that the hand holds, a frame with fewer than half the active anchors of
// the run's fullest grasp takes the hand's grasp from the nearest frame of the run that has at least
// half: the labels often thin out to two or three palm anchors as they fade (a hammer's last six
// frames), and phase 3 then lets the object slip from a hand that is still meant to hold it.
// A hand the plan releases in a frame (ContactPlan::release) is left as it is there.
#pragma once

#include <cstdint>

#include "dno/objective.h"
#include "geometry/mesh.h"
#include "geometry/table.h"

namespace hoidini::dno {

// Fills frames [first_frame, plan.frames) of every sample of `plan` as above; `object` is the mesh in
// its rest frame. Source frames may lie anywhere in the plan (the prefix too). Returns the fills over
// all samples: a gap's frame counts once, a thin grasp once per hand.
int64_t hold_lifted_frames(ContactPlan& plan, int64_t first_frame, const geometry::Mesh& object,
                           const geometry::Table& table);

}  // namespace hoidini::dno
