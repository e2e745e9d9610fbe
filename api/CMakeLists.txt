# hoidini_api: wire formats and descriptions shared by the commands and (later) the service.
add_library(hoidini_api STATIC model_summary.cpp)
target_include_directories(hoidini_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hoidini_api PUBLIC hoidini_core nlohmann_json::nlohmann_json PRIVATE hoidini_options)
