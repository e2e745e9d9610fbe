// A generation request as values (what `hoidini generate`, `hoidini eval` and the service ask the
// generator for): the prompt, the object, the scene, the start, goals, frames, samples, seed, mode,
// guidance, DNO options and threads. validate() lists every field violation (docs/generate.md has
// the limits), to_json() / request_from_json() are the service's JSON form (lowerCamelCase, proto3
// JSON: the 64-bit seed as a decimal string; docs/file-formats.md#generation-request-json).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "data/sequence.h"
#include "dno/pipeline.h"
#include "eval/prompt_checks.h"
#include "errors.h"
#include "geometry/mesh_io.h"
#include "scene_request.h"

namespace hoidini::api {

// A mesh the caller loaded, with its units decision (geometry::LoadedMesh's units, scale and note).
struct MeshObject {
  std::string name;             // what the outputs call it: the file's name (no folder) or an upload's id
  geometry::LoadedMesh loaded;  // in metres
  std::string fnv1a64;          // of the source bytes (hex): identifies the mesh in provenance
};
// Reads a mesh file (geometry::load_mesh: formats, limits, units) as a request object. Throws Error
// naming the file.
std::shared_ptr<const MeshObject> load_mesh_object(const std::string& path,
                                                   const geometry::MeshLoadOptions& options = {});
// The same from bytes in memory (an upload), `format` a mesh_formats() extension, with the files it
// refers to (`companions`: an OBJ's MTL and images; geometry::load_mesh_from_memory). The hash
// covers the companions too.
std::shared_ptr<const MeshObject> mesh_object_from_memory(const std::string& bytes, const std::string& format,
                                                          const std::string& name,
                                                          const geometry::MeshLoadOptions& options = {},
                                                          const std::map<std::string, std::string>& companions = {});

// Exactly one of: a library object's name (object_library.h), or a loaded mesh.
struct ObjectRequest {
  std::string library;
  std::shared_ptr<const MeshObject> mesh;
};

// The object's pose at one output frame: its mesh frame's translation and, optionally, rotation.
struct GoalRequest {
  int64_t frame = 0;
  std::array<double, 3> translation{};
  std::optional<std::array<double, 4>> quaternion{};  // (x, y, z, w), normalised when used
};

// The canonical start (DESIGN.md 4) when `sequence` is null, else the model's context_len frames of
// the sequence from `first_frame` on, in the sequence's own scene (its table and object).
struct StartRequest {
  std::shared_ptr<const data::Sequence> sequence;
  int64_t first_frame = 0;
};

// The DNO options a request may set; unset ones are the model profile's (generation.h).
struct DnoRequest {
  // DNO steps of phase 1 and phase 2 (dno::kEmbeddedDnoSteps for the embedded profile, else
  // kPaperDnoSteps); single_phase runs phase 1's count.
  std::optional<std::array<int64_t, 2>> steps;
  // Peak learning rates of phase 1 and phase 2 (dno::kEmbeddedDnoLr, dno::kPaperDnoLr).
  std::optional<std::array<double, 2>> lr;
  double cg_scale = 2.0;  // classifier_guidance: x0_hat's step length (dno::PipelineOptions)
  // Phase 2's contact refit interval in steps, 0 for none (dno::kEmbeddedContactRefitEvery, paper 0).
  std::optional<int64_t> contact_refit;
  // Phase 3's steps, 0 for none (dno::kEmbeddedGraspRefineSteps, paper 0).
  std::optional<int64_t> grasp_refine;
  // Noise candidates per sample, 1 for the seed's alone (dno::kEmbeddedContactCandidates, paper 1).
  std::optional<int64_t> contact_candidates;
  // The object rests until the hand moves it and after it is released (dno/object_rest.h; embedded on, paper off).
  std::optional<bool> object_rest;
  // {"steps", "lr", "cgScale", "contactRefit", "graspRefine", "contactCandidates", "objectRest"},
  // unset ones null.
  nlohmann::json to_json() const;
};

// The limits validate() applies (the service shows its own in /v1/info).
struct RequestLimits {
  int64_t max_prompt_bytes = 1000;
  int64_t max_frames = 4000;
  int64_t max_samples = 16;
  int64_t max_dno_steps = 5000;
  int max_threads = 256;
};

struct GenerationRequest {
  std::string prompt;
  ObjectRequest object;
  SceneRequest scene;
  std::optional<double> table_height;  // replaces the scene's table height
  StartRequest start;
  std::vector<GoalRequest> goals;      // optimised in phase 1 (docs/dno.md)
  int64_t frames = 115;                // output frames at 20 fps, the start included
  int64_t samples = 1;                 // generated as one batch
  std::optional<uint64_t> seed;        // unset: the generator draws one and records it
  dno::Mode mode = dno::Mode::Hoidini;
  double guidance = 3.0;               // classifier-free guidance scale (spec 5.9)
  DnoRequest dno;
  bool keep_phases = false;            // also return each sample's phase-0 (and phase-1) output
  int threads = 0;                     // OpenMP threads of the job; 0: the calling thread's
  // A person's labels of the prompt (eval/prompt_checks.h): each output then carries the prompt
  // checks. Evaluation's; not part of the service's body.
  std::optional<eval::PromptLabels> labels;

  // Every violation of the limits and of the rules that need no model or library (those the
  // generator checks in its own terms: generator.h). Empty when the request is well formed.
  std::vector<FieldViolation> validate(const RequestLimits& limits = {}) const;
  // The request in the service's JSON form: a mesh object as its description (name, format, units,
  // scale, hash), not its bytes; a given start (not part of the service's body) as {"sequence",
  // "firstFrame"}; no threads.
  nlohmann::json to_json() const;
};

// Resolves a service request's {"meshId": ...} object: the stored mesh, or null when unknown.
using MeshResolver = std::function<std::shared_ptr<const MeshObject>(const std::string& mesh_id)>;

// The service's JSON body -> a request, adding a violation per missing, unknown or mistyped field
// (threads and start are not part of the service's body). The object is {"library": NAME},
// {"meshId": ID} (through `resolve`) or {"mesh": {"format", "data" (base64), "units"}}; an inline
// mesh larger than limits.max_mesh_bytes decoded or unreadable is a violation of "object.mesh.data".
struct JsonRequestLimits : RequestLimits {
  int64_t max_mesh_bytes = int64_t{64} << 20;
};
GenerationRequest request_from_json(const nlohmann::json& body, std::vector<FieldViolation>& violations,
                                    const MeshResolver& resolve = {}, const JsonRequestLimits& limits = {});

// The description of a violation by an unknown mode name ("must be one of hoidini, ..., got 'fast'").
std::string mode_choice(const std::string& name);

// "auto", "metres", "centimetres", "millimetres" -> Units; nullopt for another name.
std::optional<geometry::Units> parse_units(const std::string& name);

}  // namespace hoidini::api
