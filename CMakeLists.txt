cmake_minimum_required(VERSION 3.25)   # Debian 12 ships 3.25.1
project(hoidini VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  # Tests must be optimised: Eigen at -O0 is ~100x slower and gradient checks would time out.
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(HOIDINI_NATIVE "Compile for this CPU (-march=native); without it Eigen falls back to SSE2" ON)
option(HOIDINI_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HOIDINI_TSAN "Build with ThreadSanitizer (run at one OpenMP thread: libgomp is not instrumented)" OFF)
option(HOIDINI_BUILD_TESTS "Build the test suite" ON)

include(GNUInstallDirs)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

find_package(Eigen3 3.4 REQUIRED CONFIG)
find_package(OpenMP REQUIRED)                      # without it Eigen GEMM is single-threaded
find_package(nlohmann_json 3.11 REQUIRED CONFIG)
find_package(embree 3 REQUIRED CONFIG)             # target `embree` (no namespace); rays need mask 0xFFFFFFFF
find_package(assimp 5.2 REQUIRED CONFIG)           # assimp::assimp; the config says 5.2.4, so not 5.2.5
find_package(meshoptimizer 0.18 REQUIRED CONFIG)   # meshoptimizer::meshoptimizer; 0.18 adds `options` to simplify
find_package(TinyGLTF 2.7 REQUIRED CONFIG)         # TinyGLTF::TinyGLTF; its implementation is in the .so (no TINYGLTF_IMPLEMENTATION)

# Options every target of ours compiles with (not propagated to dependencies).
add_library(hoidini_options INTERFACE)
target_compile_options(hoidini_options INTERFACE
  -Wall -Wextra
  $<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>   # GCC 12 false positives inside Eigen's AVX-512 kernels
  $<$<BOOL:${HOIDINI_NATIVE}>:-march=native>
  # Paths relative to the trees in __FILE__ and debug information: no source or build path in the
  # binaries (an installed tree moves). The build tree's map comes last, so it wins inside it.
  -ffile-prefix-map=${PROJECT_SOURCE_DIR}/=
  -ffile-prefix-map=${CMAKE_BINARY_DIR}/=build/)
if(HOIDINI_SANITIZE AND HOIDINI_TSAN)
  message(FATAL_ERROR "HOIDINI_SANITIZE (ASan) and HOIDINI_TSAN cannot be combined")
endif()
if(HOIDINI_TSAN)
  target_compile_options(hoidini_options INTERFACE -fsanitize=thread -fno-omit-frame-pointer)
  target_link_options(hoidini_options INTERFACE -fsanitize=thread)
endif()
if(HOIDINI_SANITIZE)
  target_compile_options(hoidini_options INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(hoidini_options INTERFACE -fsanitize=address,undefined)
endif()

add_subdirectory(core)
add_subdirectory(api)
add_subdirectory(tools)
add_subdirectory(server)

# The data the binaries find beside themselves (api/data_paths.h): installed as
# <prefix>/<datadir>/hoidini, at HOIDINI_DATA_FROM_BIN from <prefix>/<bindir>; in the build tree the
# same place from build/bin holds links to the sources, so that build/bin/hoidini runs unchanged.
# Pairs of source path and place under the data folder.
set(HOIDINI_DATA
  models/embedded.safetensors models/embedded.safetensors
  models/action_classifier.safetensors models/action_classifier.safetensors
  assets/body/builtin_body.safetensors body/builtin_body.safetensors
  assets/objects objects
  scripts/plot_training.py scripts/plot_training.py
  client/web web)
set(HOIDINI_SHARE ${CMAKE_INSTALL_DATADIR}/hoidini)
file(RELATIVE_PATH HOIDINI_DATA_FROM_BIN /${CMAKE_INSTALL_BINDIR} /${HOIDINI_SHARE})
get_filename_component(HOIDINI_BUILD_DATA ${CMAKE_RUNTIME_OUTPUT_DIRECTORY}/${HOIDINI_DATA_FROM_BIN} ABSOLUTE)
set_source_files_properties(api/data_paths.cpp TARGET_DIRECTORY hoidini_api PROPERTIES COMPILE_DEFINITIONS
  HOIDINI_DATA_FROM_BIN="${HOIDINI_DATA_FROM_BIN}")
while(HOIDINI_DATA)
  list(POP_FRONT HOIDINI_DATA source place)
  get_filename_component(dir ${HOIDINI_BUILD_DATA}/${place} DIRECTORY)
  file(MAKE_DIRECTORY ${dir})
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${source} ${HOIDINI_BUILD_DATA}/${place} SYMBOLIC)
  get_filename_component(dest ${HOIDINI_SHARE}/${place} DIRECTORY)
  if(place STREQUAL "web")  # installed below: its own files and the npm files it names
  elseif(IS_DIRECTORY ${PROJECT_SOURCE_DIR}/${source})
    install(DIRECTORY ${PROJECT_SOURCE_DIR}/${source}/ DESTINATION ${HOIDINI_SHARE}/${place})
  elseif(source MATCHES "\\.py$")
    install(PROGRAMS ${PROJECT_SOURCE_DIR}/${source} DESTINATION ${dest})
  else()
    install(FILES ${PROJECT_SOURCE_DIR}/${source} DESTINATION ${dest})
  endif()
endwhile()

# The web page (server/web_files.h): client/web but its npm set-up, and the pinned three.js files
# vendor.txt names from client/web/node_modules (scripts/install-deps runs npm ci there).
set(web ${PROJECT_SOURCE_DIR}/client/web)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${web}/vendor.txt)
install(DIRECTORY ${web}/ DESTINATION ${HOIDINI_SHARE}/web
        PATTERN node_modules EXCLUDE PATTERN package.json EXCLUDE PATTERN package-lock.json EXCLUDE)
if(EXISTS ${web}/vendor.txt)
  file(STRINGS ${web}/vendor.txt web_vendor REGEX "^[^#]")
  foreach(f IN LISTS web_vendor)
    if(NOT EXISTS ${web}/node_modules/${f})
      message(FATAL_ERROR "client/web/node_modules/${f} is missing (client/web/vendor.txt names it): run scripts/install-deps")
    endif()
    get_filename_component(d ${f} DIRECTORY)
    install(FILES ${web}/node_modules/${f} DESTINATION ${HOIDINI_SHARE}/web/node_modules/${d})
  endforeach()
endif()

if(HOIDINI_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
