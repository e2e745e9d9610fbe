// The object rests where nothing moves it (ours, embedded profile; docs/dno.md "Object rest"): in the
// contact plan, from the end of the start until the object is first moved by the hand (lifted off
// the top, geometry::Table::at_table_height, or with a contact label on: a slide) and held still
// kGraspFrames more, it keeps the start's last pose, and the motion blends in over `blend` frames
// (the offset the drift had built up fades out, so the path has no jump); after the last such
// frame, it keeps the pose of the frame after it, raised onto the top when it sank under it. No hand
// reaches the object in the first kReachFrames after the start: their contact labels are cleared
// and a lift there waits. A lift before the first labelled frame is the hand's: that frame's labels
// and contact points are carried back to it, so phase 2 brings the hand there first. Frames the plan releases (ContactPlan::release)
// never count as moved, and an object landing there is also lowered onto the top: the hand let go
// of it. The model's plans let an untouched object drift and sink a centimetre or two at table
// height before the hand arrives (docs/results.md, issue 16).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "dno/objective.h"
#include "geometry/mesh.h"
#include "geometry/table.h"
#include "repr/normalizer.h"

namespace hoidini::dno {

inline constexpr int64_t kReachFrames = 10;  // 0.5 s at 20 fps: the hands start ~45 cm from the object
inline constexpr int64_t kGraspFrames = 3;   // the hand holds the object still before it moves it

// Edits sample b's generated frames [prefix_frames, frames) of the plan in place (object poses,
// contact labels and points). Returns, per sample and frame [B * frames], whether the frame's object
// pose changed.
std::vector<uint8_t> rest_object(ContactPlan& plan, int64_t prefix_frames, const geometry::Mesh& object,
                                 const geometry::Table& table, int64_t blend = 10);

// Before a release (ContactPlan::release from frame `from`), the hand sets the object down and holds
// it still: from frame from - kSettleFrames on, every sample's object keeps that frame's pose moved
// onto the top (raised or lowered by its lowest vertex's height over it), blended in over the `blend`
// frames before (the offset fades in, no jump), so it is at rest through the end. The prompt's end
// goals are met within a centimetre or so, not exactly: without this an object let go of 9 mm over
// the top dropped there, and the end of a put-down was not still (docs/results.md). Returns, per
// sample and frame, whether the pose changed; nothing when from - kSettleFrames - blend < first_frame.
inline constexpr int64_t kSettleFrames = 7;
std::vector<uint8_t> settle_object(ContactPlan& plan, int64_t first_frame, int64_t from, const geometry::Mesh& object,
                                   const geometry::Table& table, int64_t blend = 5);

// A rest mid-way, the hand still on it (a move that then goes back, PipelineOptions::rest_between):
// frames [frames[0], frames[1]) keep frame frames[0]'s pose moved onto the top, the offset faded in
// over the `blend` frames before and out over the `blend` frames after, so the object lies still
// there and the path has no jump. Returns, per sample and frame, whether the pose changed; nothing
// when frames[0] - blend < first_frame or the window is empty or runs past the plan.
std::vector<uint8_t> rest_between(ContactPlan& plan, int64_t first_frame,
                                  const std::array<int64_t, 2>& frames, const geometry::Mesh& object,
                                  const geometry::Table& table, int64_t blend = 5);

// Before a release (from frame `from`), the hand carries the object to where it is let go of: when
// the plan still moves the object after its last labelled frame L in [first_frame, from) (a vertex
// more than kCarryMotion from where it was at L), frames (L, from) take L's labels and contact points
// (but for a hand the plan releases there) and any of them in which the object lies sunk under the
// top is raised onto it. Without this the model's labels ended before the end goals (215 frames:
// the object fell 9 cm and rested 8 cm from the spot asked; docs/results.md). Returns, per sample and
// frame, whether the object's pose changed.
inline constexpr double kCarryMotion = 0.01;  // m
std::vector<uint8_t> carry_to_release(ContactPlan& plan, int64_t first_frame, int64_t from,
                                      const geometry::Mesh& object, const geometry::Table& table);

// Writes the plan's object poses of the changed generated frames (and of the frame before each, whose
// velocity feature leads into it) into r's normalised features, so that they decode to the plan's
// poses; the start's frames stay as given.
void write_plan_object(diffusion::Rollout<float>& r, const ContactPlan& plan, const std::vector<uint8_t>& changed,
                       const repr::Normalizer& normalizer, int64_t prefix_frames);

}  // namespace hoidini::dno
