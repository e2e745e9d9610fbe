# Offline commands.
add_executable(hoidini hoidini.cpp)
target_link_libraries(hoidini PRIVATE hoidini_api hoidini_core hoidini_options)

# The C++ half of scripts/bench-denoiser (not part of CI).
add_executable(hoidini-bench hoidini_bench.cpp peak_flops.cpp)
target_link_libraries(hoidini-bench PRIVATE hoidini_core hoidini_options Eigen3::Eigen nlohmann_json::nlohmann_json)

# Regenerates the built-in object library (assets/objects); deterministic to the byte.
add_executable(make_objects make_objects.cpp)
target_link_libraries(make_objects PRIVATE hoidini_core hoidini_options nlohmann_json::nlohmann_json OpenMP::OpenMP_CXX)
target_compile_options(make_objects PRIVATE -ffp-contract=off)   # identical vertices on every machine
