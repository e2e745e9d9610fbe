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
  nn/cphoi_config.cpp
  nn/cphoi.cpp
  nn/guided_denoiser.cpp
  nn/model_file.cpp
  nn/init.cpp
  nn/pointnet2.cpp
  nn/optim.cpp
  body/body_model.cpp
  body/rotations.cpp
  body/kinematics.cpp
  body/skinning.cpp
  repr/features.cpp
  repr/normalizer.cpp
)
# FPS and radius picks must see distances rounded as PyTorch rounds them: no FMA contraction.
set_source_files_properties(nn/pointnet2.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
target_include_directories(hoidini_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hoidini_core
  PUBLIC OpenMP::OpenMP_CXX
  PRIVATE hoidini_options Eigen3::Eigen nlohmann_json::nlohmann_json)
