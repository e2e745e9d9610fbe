# hoidini_api: the job layer the command line and the service both call: request types with
# validate() and their JSON, the generator (model, body and object library loaded once) running one
# request in memory, the output folder, the exporters (animation JSON, GLB), model summaries, the
# data paths of an installed tree. No source path is compiled in (api/data_paths.h).
add_library(hoidini_api STATIC
  errors.cpp
  json_fields.cpp
  base64.cpp
  hash.cpp
  quaternion.cpp
  data_paths.cpp
  object_library.cpp
  scene_request.cpp
  generation_request.cpp
  generation.cpp
  job.cpp
  prompt_goals.cpp
  job_export.cpp
  generator.cpp
  output_folder.cpp
  model_summary.cpp
  animation.cpp
  animation_json.cpp
  glb_writer.cpp
  demo_animation.cpp)
target_include_directories(hoidini_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hoidini_api PUBLIC hoidini_core nlohmann_json::nlohmann_json PRIVATE hoidini_options TinyGLTF::TinyGLTF)
set_source_files_properties(job_export.cpp PROPERTIES COMPILE_DEFINITIONS HOIDINI_VERSION="${PROJECT_VERSION}")
