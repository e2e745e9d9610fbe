# Meshes, sampling and Embree queries: part of hoidini_core (DESIGN.md 3).
target_sources(hoidini_core PRIVATE
  mesh.cpp
  clean.cpp
  mesh_io.cpp
  appearance.cpp
  sealed_files.cpp
  simplify.cpp
  decimate.cpp
  sampling.cpp
  topology.cpp
  isosurface.cpp
  scene.cpp
  table.cpp)
# The object library (tools/make_objects) must come out byte-identical on every machine: no FMA
# contraction in the code that computes its vertices.
set_source_files_properties(mesh.cpp clean.cpp isosurface.cpp decimate.cpp TARGET_DIRECTORY hoidini_core
                            PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
target_link_libraries(hoidini_core PRIVATE embree assimp::assimp meshoptimizer::meshoptimizer)
