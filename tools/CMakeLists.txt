# hoidini_args: the option parser and the one-line failure message, shared by `hoidini` and
# `hoidini-server` (server/), which has its own flags but the same parsing and wording.
add_library(hoidini_args STATIC cli/args.cpp cli/messages.cpp)
target_include_directories(hoidini_args PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cli)
target_link_libraries(hoidini_args PRIVATE hoidini_options)

# hoidini_cli: the command line's pieces (argument parsing, the progress bar, the subcommands), a
# library so that tests can reach them; `hoidini` is its main().
add_library(hoidini_cli STATIC
  cli/interrupt.cpp
  cli/progress_bar.cpp
  cli/request_flags.cpp
  cli/generate_command.cpp
  cli/eval_table.cpp
  cli/eval_command.cpp
  cli/prompt_set.cpp
  cli/prompt_eval.cpp
  cli/dataset_objects.cpp
  cli/classifier_command.cpp
  cli/train_command.cpp
  cli/synthesize.cpp
  cli/dataset_commands.cpp
  cli/info_command.cpp
  cli/demo_command.cpp)
target_include_directories(hoidini_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cli)
target_link_libraries(hoidini_cli PUBLIC hoidini_args hoidini_api hoidini_core PRIVATE hoidini_options)
set_source_files_properties(cli/eval_command.cpp cli/prompt_eval.cpp PROPERTIES COMPILE_DEFINITIONS
  HOIDINI_VERSION="${PROJECT_VERSION}")
add_executable(hoidini hoidini.cpp)
target_link_libraries(hoidini PRIVATE hoidini_cli hoidini_options)

# The C++ half of scripts/bench-denoiser (not part of CI).
add_executable(hoidini-bench hoidini_bench.cpp peak_flops.cpp)
target_link_libraries(hoidini-bench PRIVATE hoidini_api hoidini_core hoidini_options Eigen3::Eigen nlohmann_json::nlohmann_json)

# The built-in body's generator (assets/body/). No FMA contraction: the same bytes on every machine.
add_library(hoidini_body_gen STATIC body_gen/shape.cpp body_gen/surface.cpp body_gen/build_mesh.cpp
                                    body_gen/rig.cpp)
target_include_directories(hoidini_body_gen PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_options(hoidini_body_gen PRIVATE -ffp-contract=off)
target_link_libraries(hoidini_body_gen PUBLIC hoidini_core PRIVATE hoidini_options)
add_executable(make_body make_body.cpp)
target_compile_options(make_body PRIVATE -ffp-contract=off)
target_link_libraries(make_body PRIVATE hoidini_body_gen hoidini_core hoidini_options)
# Regenerates the built-in object library (assets/objects); deterministic to the byte.
add_executable(make_objects make_objects.cpp)
target_link_libraries(make_objects PRIVATE hoidini_core hoidini_options nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
target_compile_options(make_objects PRIVATE -ffp-contract=off)   # identical vertices on every machine

install(TARGETS hoidini RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
