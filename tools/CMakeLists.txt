# Offline commands.
add_executable(hoidini hoidini.cpp)
target_link_libraries(hoidini PRIVATE hoidini_api hoidini_core hoidini_options)

# The C++ half of scripts/bench-denoiser (not part of CI).
add_executable(hoidini-bench hoidini_bench.cpp peak_flops.cpp)
target_link_libraries(hoidini-bench PRIVATE hoidini_core hoidini_options Eigen3::Eigen nlohmann_json::nlohmann_json)
