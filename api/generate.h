// `hoidini generate`: text + object -> interaction samples (docs/generate.md): the CPHOI model
// sampled autoregressively with DDIM and classifier-free guidance from the canonical scene's start
// (or a --scene file's), steered by the two-phase noise optimisation or one of its baselines
// (core/dno/pipeline.h, --mode), decoded and written as sample_<k>.json (docs/animation-json.md,
// with the sample's metrics) and sample_<k>.glb per sample, losses.csv (every DNO step's loss terms)
// and run.json (the run's metrics and timings: the only file that differs between identical runs).
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "diffusion/start_state.h"
#include "dno_request.h"
#include "geometry/mesh.h"

namespace hoidini::api {

// The object at a frame: its mesh frame's world translation and, optionally, rotation.
struct GoalSpec {
  int64_t frame = 0;
  std::array<double, 3> translation{};
  std::optional<std::array<double, 4>> quaternion;  // (x, y, z, w), unit
};
// "FRAME:X,Y,Z[:QX,QY,QZ,QW]"; the quaternion is normalised. Throws Error on a malformed value.
GoalSpec parse_goal(const std::string& text);

inline constexpr int64_t kMaxFrames = 4000, kMaxSamples = 16;
inline constexpr double kMinTableHeight = 0.3, kMaxTableHeight = 1.5;

struct GenerateRequest {
  std::string prompt;
  std::string object;    // a library name (object_library.h) or a mesh path
  std::string model;     // empty: default_model_path()
  std::string scene;     // optional scene JSON file (docs/file-formats.md)
  int64_t frames = 115;  // output frames, the prefix included
  int64_t samples = 1;
  uint64_t seed = 0;
  std::optional<double> table_height;  // overrides the scene's
  std::vector<GoalSpec> goals;
  double guidance = 3.0;  // classifier-free guidance scale (spec 5.9)
  std::string mode = "hoidini";  // dno::parse_mode
  DnoRequest dno;
  bool keep_phases = false;  // also write sample_<k>_phase0 (and _phase1) .json/.glb
  std::string out_dir;
  // Called after every step (denoiser steps of plain sampling, DNO or guidance steps otherwise):
  // done of total, and a note naming the phase, segment, step and loss.
  std::function<void(int64_t done, int64_t total, const std::string& note)> progress;
  std::function<bool()> cancelled;  // checked before every step; true stops the job (Error, nothing written)
};

// $HOIDINI_MODEL when set, else the source tree's models/embedded.safetensors (compiled in).
std::string default_model_path();

// A scene file resolved against the object mesh: table, object pose (default: in front of the right
// hand) and start pose; table_height, when set, replaces the table's height. Throws Error naming the
// file and key on a bad file.
diffusion::SceneSpec read_scene(const std::string& path, const geometry::Mesh& object,
                                std::optional<double> table_height);

struct GenerateResult {
  std::vector<std::string> files;  // written, in order
  nlohmann::json timings;          // seconds per stage
  nlohmann::json metrics;          // per output: {output, metrics}
};

// Checks the request, loads everything, samples, and only then writes DIR (created when missing;
// each file atomically; on a failed write the files written so far are removed). Throws Error
// with a one-line message.
GenerateResult run_generate(const GenerateRequest& request);

}  // namespace hoidini::api
