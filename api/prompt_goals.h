// Object goals for what a prompt asks, when the request names none (docs/dno.md, "Goals from the
// prompt"): phase 1 (object-centric) then plans an object trajectory that does it, and phase 2 moves
// the body to realise it. From the prompt's reading (nn::PromptReading: action, hand, end state,
// direction and distance) and the resolved scene, in the person's frame at the start (forward:
// the start pose's heading; right: forward turned -90° about z):
//   put it back (end at_start)   the start pose's location over the last 14 frames;
//   put it down (end on_table)   the same (a spot it is known to rest on);
//   move / place / carry         the start spot moved along the direction (the one with the most
//                                room when none is named) by the distance (kDefaultMove when none),
//                                shortened until the object's footprint stays on the table and
//                                within reach; at the last frame, or at rest there mid-way (three
//                                goals over u 0.45-0.6) when it is to go back;
//   drink                        the object's top at the start body's mouth point, tilted toward the
//                                face, over two frames mid-motion;
//   pour                         raised and tipped about the forward axis toward the midline;
//   shake                        at chest height, alternately to either side every few frames;
//   inspect / look at            held up before the eyes (its centre 30 cm in front of the mouth),
//                                location only, over two frames mid-motion;
//   lift (no drink, pour, shake, inspect or pass to raise it)
//                                above its start (20 cm; 10 for "a little", 35 for "high", or the
//                                height stated), location only, over two frames mid-motion; when it
//                                is then put down, back or moved, earlier and on the line from the
//                                start spot to the end spot (carried there raised); moved and
//                                back, half way out and half way home;
//   keep holding it (end held)   above its start at the last frame, as high as a lift goes (unless
//                                it is moved);
//   pass                         held before the chest on the midline around the hand-over mid-motion,
//                                and the second hand takes it there (dno::Hands::Pass);
//   both hands, carry            the second hand holds it too (dno::Hands::Both);
//   left or right hand           that hand holds it alone (dno::Hands::Named).
// An object left resting at the end (put back, down, moved) is also let go of: the hands are kept
// clear of it over the last kReleaseFrames frames (release_from).
// Frames are output frames ([0, frames)); the first kStillFrames keep the start pose (dno's own
// goal), so an action's frames lie after them.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "body/body_model.h"
#include "diffusion/start_state.h"
#include "dno/pipeline.h"
#include "geometry/mesh.h"
#include "nn/prompt_reading.h"

namespace hoidini::api {

inline constexpr double kDefaultMove = 0.2;  // m, a move without a distance
inline constexpr int64_t kStillFrames = 28;  // dno's return_to_start head

inline constexpr int64_t kReleaseFrames = 8;  // the last frames, hands clear of an object left at rest

struct PromptGoals {
  std::vector<dno::GoalTarget> goals;
  // The first frame of the last kReleaseFrames when the object is to be left resting at the end
  // (dno::PipelineOptions::release_from); -1 otherwise.
  int64_t release_from = -1;
  // A move that then goes back: the frames it rests at its spot mid-way, [first, last + 1) of its
  // goals there (dno::PipelineOptions::rest_between); {-1, -1} otherwise.
  std::array<int64_t, 2> rest_between{-1, -1};
  // Both hands (a prompt naming both, or a carry) or a hand-over (pass; its frame), in the person's
  // frame (dno::PipelineOptions::second_hand).
  dno::SecondHand second_hand;
  // A drink: the sip's frames and the mouth's place in the object's frame (dno::PipelineOptions::mouth).
  dno::MouthGoal mouth;
  std::vector<std::string> said;  // one line per kind of goal, for the result's warnings
};

// The object starts at scene.object (default_object_pose when unset). No goals for an action
// when frames <= kStillFrames + 4.
PromptGoals prompt_goals(const nn::PromptReading& reading, const diffusion::SceneSpec& scene,
                         const geometry::Mesh& mesh, const body::BodyModel& body, int64_t frames);

}  // namespace hoidini::api
