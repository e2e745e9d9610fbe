# hoidini_core: the method, no I/O frameworks in its public headers.
add_library(hoidini_core STATIC
  nn/check.cpp
  nn/atomic_file.cpp
  nn/arena.cpp
  nn/gemm.cpp
  nn/param_store.cpp
  nn/safetensors.cpp
  nn/linear.cpp
  nn/activations.cpp
  nn/layer_norm.cpp
  nn/batch_norm.cpp
  nn/dropout.cpp
  nn/attention.cpp
  nn/transformer.cpp
  nn/embeddings.cpp
  nn/text_encoder.cpp
  nn/prompt_reading.cpp
  nn/cphoi_config.cpp
  nn/cphoi.cpp
  nn/guided_denoiser.cpp
  nn/model_file.cpp
  nn/init.cpp
  nn/pointnet2.cpp
  nn/optim.cpp
  nn/action_net.cpp
  body/body_model.cpp
  body/rotations.cpp
  body/kinematics.cpp
  body/skinning.cpp
  body/body_io.cpp
  body/builtin_body.cpp
  repr/features.cpp
  repr/normalizer.cpp
)
# FPS and radius picks must see distances rounded as PyTorch rounds them: no FMA contraction.
set_source_files_properties(nn/pointnet2.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
target_include_directories(hoidini_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hoidini_core
  PUBLIC OpenMP::OpenMP_CXX
  PRIVATE hoidini_options Eigen3::Eigen nlohmann_json::nlohmann_json)
add_subdirectory(geometry)   # adds its sources and the Embree, assimp, meshoptimizer links
# .npz archives (a user's SMPL-X model) are zips: zlib's minizip, which assimp links anyway.
target_sources(hoidini_core PRIVATE io/npz.cpp io/json_file.cpp io/read_file.cpp)
find_package(PkgConfig REQUIRED)
pkg_check_modules(MINIZIP REQUIRED IMPORTED_TARGET GLOBAL minizip)
target_link_libraries(hoidini_core PRIVATE PkgConfig::MINIZIP)
target_sources(hoidini_core PRIVATE body/smplx_loader.cpp)   # a user-supplied SMPL-X model as a BodyModel
# DNO loss terms, forward + gradient (spec 11), and the quality metrics of a motion (spec 14).
target_sources(hoidini_core PRIVATE
  losses/common.cpp
  losses/body_vertices.cpp
  losses/scene_losses.cpp
  losses/object_losses.cpp
  losses/contact.cpp
  losses/release.cpp
  losses/penetration.cpp
  losses/motion_losses.cpp
  losses/body_object.cpp
  losses/mouth.cpp)
# A generated sample in the world (decode + FK + skinning), and the metrics of motions and samples.
target_sources(hoidini_core PRIVATE repr/world_motion.cpp eval/metrics.cpp eval/sample_metrics.cpp eval/diversity.cpp
  eval/motion_view.cpp eval/plausibility.cpp eval/prompt_checks.cpp eval/action_features.cpp eval/action_classifier.cpp
  eval/realism.cpp)
# Poses edited by inverse kinematics and grasp closing (the demo, synthetic data, start poses).
target_sources(hoidini_core PRIVATE body/pose.cpp body/ik.cpp body/grasp.cpp body/face.cpp)
# Motions made by the library (the scripted demo) and the interaction datasets.
target_sources(hoidini_core PRIVATE data/reach.cpp data/demo_motion.cpp data/sequence.cpp)
# The synthetic interactions of the embedded profile's training set, labelled like GRAB's.
target_sources(hoidini_core PRIVATE data/synth_motion.cpp data/synth_labels.cpp)
# Diffusion: the schedule and x0 objective, DDIM with guidance, the autoregressive rollout, start states.
target_sources(hoidini_core PRIVATE diffusion/schedule.cpp diffusion/sampler.cpp diffusion/start_state.cpp
  diffusion/chain_grad.cpp)
# DNO (spec 9-11): the optimiser, the segment objective, the two-phase pipeline and its baselines.
target_sources(hoidini_core PRIVATE dno/object_rest.cpp dno/unheld_grasp.cpp dno/second_hand.cpp dno/contact_hold.cpp dno/contact_refit.cpp dno/decorrelation.cpp dno/grasp_refine.cpp dno/optimizer.cpp dno/objective.cpp dno/pipeline.cpp)
# Training windows and their augmentations (spec 7.2).
target_sources(hoidini_core PRIVATE data/windows.cpp)
# The trainer (spec 6.2, 7): data pipeline, optimisation, validation, checkpoints.
target_sources(hoidini_core PRIVATE train/training_data.cpp train/trainer.cpp train/presets.cpp train/action_trainer.cpp)
# PLY vertices in file order (GRAB names its table corners by vertex id).
target_sources(hoidini_core PRIVATE io/ply_vertices.cpp)
# GRAB sequences (flattened by scripts/grab_flatten.py) with a user's SMPL-X model as interaction sequences.
target_sources(hoidini_core PRIVATE data/grab_reader.cpp data/grab_prompts.cpp data/grab_import.cpp)
