# hoidini_core: the method, no I/O frameworks in its public headers.
add_library(hoidini_core STATIC
  nn/check.cpp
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
  nn/optim.cpp
)
target_include_directories(hoidini_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hoidini_core
  PUBLIC OpenMP::OpenMP_CXX
  PRIVATE hoidini_options Eigen3::Eigen nlohmann_json::nlohmann_json)
