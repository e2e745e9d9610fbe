# hoidini_api: what the commands and (later) the service write and describe: animation JSON and GLB,
# model summaries.
add_library(hoidini_api STATIC
  model_summary.cpp
  animation.cpp
  animation_json.cpp
  glb_writer.cpp
  object_library.cpp
  demo_animation.cpp
  progress_bar.cpp
  train_command.cpp
  synthesize.cpp)
target_include_directories(hoidini_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hoidini_api PUBLIC hoidini_core nlohmann_json::nlohmann_json PRIVATE hoidini_options TinyGLTF::TinyGLTF)
# The built-in object library in the source tree; HOIDINI_OBJECTS overrides it at run time.
set_source_files_properties(object_library.cpp PROPERTIES COMPILE_DEFINITIONS
  HOIDINI_OBJECTS_DEFAULT="${PROJECT_SOURCE_DIR}/assets/objects")
# `hoidini generate`: the default model in the source tree ($HOIDINI_MODEL overrides it at run time).
# `hoidini eval`: the modes on held-out sequences against the data (docs/eval.md).
target_sources(hoidini_api PRIVATE dno_request.cpp generation.cpp generate.cpp eval_command.cpp)
set_source_files_properties(eval_command.cpp PROPERTIES COMPILE_DEFINITIONS HOIDINI_VERSION="${PROJECT_VERSION}")
set_source_files_properties(generate.cpp PROPERTIES COMPILE_DEFINITIONS
  "HOIDINI_MODEL_DEFAULT=\"${PROJECT_SOURCE_DIR}/models/embedded.safetensors\";HOIDINI_VERSION=\"${PROJECT_VERSION}\"")
# The training command plots its curves with the source tree's script.
set_source_files_properties(train_command.cpp PROPERTIES COMPILE_DEFINITIONS
  HOIDINI_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
