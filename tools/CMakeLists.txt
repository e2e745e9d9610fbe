# Offline commands.
add_executable(hoidini-bench hoidini_bench.cpp peak_flops.cpp)
target_link_libraries(hoidini-bench PRIVATE hoidini_core hoidini_options Eigen3::Eigen nlohmann_json::nlohmann_json)
