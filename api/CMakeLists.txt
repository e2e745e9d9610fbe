# hoidini_api: what the commands and (later) the service write and describe: animation JSON and GLB,
# model summaries.
add_library(hoidini_api STATIC
  model_summary.cpp
  animation.cpp
  animation_json.cpp
  glb_writer.cpp)
target_include_directories(hoidini_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hoidini_api PUBLIC hoidini_core nlohmann_json::nlohmann_json PRIVATE hoidini_options TinyGLTF::TinyGLTF)
