find_package(GTest 1.12 REQUIRED CONFIG)
include(GoogleTest)

# Debian's interpreter: the python3 first on PATH may be another one without torch.
set(HOIDINI_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with Debian's python3-torch, for the parity twins")

add_library(hoidini_test_support STATIC
  support/gradcheck.cpp
  support/compare.cpp
  support/twin.cpp
  support/parity.cpp
  support/cphoi_fixture.cpp
  support/commands.cpp
  support/assets.cpp)
target_include_directories(hoidini_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(hoidini_test_support PRIVATE
  HOIDINI_PYTHON="${HOIDINI_PYTHON}"
  HOIDINI_REFERENCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/reference"
  HOIDINI_JS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/js"
  HOIDINI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(hoidini_test_support PUBLIC hoidini_core hoidini_api GTest::gtest PRIVATE hoidini_options)

# hoidini_test(<name> LABEL <unit|gradcheck|parity|integration> SOURCES <files...>)
function(hoidini_test name)
  cmake_parse_arguments(T "" "LABEL;TIMEOUT" "SOURCES" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE hoidini_test_support hoidini_core hoidini_options GTest::gtest_main
                                        Eigen3::Eigen nlohmann_json::nlohmann_json)
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 900)
  endif()
  # An integration test runs whole jobs on OpenMP teams of every core: two at once oversubscribe the
  # cores, and libgomp's threads then spin at barriers for a sibling that is not running (a 76 s
  # test took over 900 s beside another). They take the machine to themselves, like server_pytest.
  set(exclusive "")
  if(T_LABEL STREQUAL "integration")
    set(exclusive PROCESSORS 2 RESOURCE_LOCK cores)
  endif()
  gtest_discover_tests(${name} PROPERTIES LABELS ${T_LABEL} TIMEOUT ${T_TIMEOUT} ${exclusive}
                       DISCOVERY_TIMEOUT 60)
endfunction()

hoidini_test(test_parity_layers LABEL parity SOURCES parity/test_parity_layers.cpp)
hoidini_test(test_parity_action_net LABEL parity SOURCES parity/test_parity_action_net.cpp)
hoidini_test(test_parity_text LABEL parity SOURCES parity/test_parity_text.cpp)
hoidini_test(test_grad_text LABEL gradcheck SOURCES gradcheck/test_grad_text.cpp)
hoidini_test(test_tokenizer LABEL unit SOURCES unit/test_tokenizer.cpp)
hoidini_test(test_grad_cphoi LABEL gradcheck SOURCES gradcheck/test_grad_cphoi.cpp)
hoidini_test(test_grad_chain LABEL gradcheck SOURCES gradcheck/test_grad_chain.cpp)
hoidini_test(test_grad_dno LABEL gradcheck SOURCES gradcheck/test_grad_dno.cpp)
hoidini_test(test_grad_objective LABEL gradcheck SOURCES gradcheck/test_grad_objective.cpp)
hoidini_test(test_dno LABEL unit SOURCES unit/test_dno.cpp)
target_compile_definitions(test_dno PRIVATE HOIDINI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
hoidini_test(test_parity_pointnet LABEL parity SOURCES parity/test_parity_pointnet.cpp)
hoidini_test(test_grad_pointnet LABEL gradcheck SOURCES gradcheck/test_grad_pointnet.cpp)
hoidini_test(test_unit_pointnet LABEL unit SOURCES unit/test_pointnet_sampling.cpp)
hoidini_test(test_parity_cphoi LABEL parity SOURCES parity/test_parity_cphoi.cpp)
hoidini_test(test_grad_layers LABEL gradcheck SOURCES gradcheck/test_grad_layers.cpp)
hoidini_test(test_safetensors LABEL unit SOURCES unit/test_safetensors.cpp)
hoidini_test(test_files LABEL unit SOURCES unit/test_files.cpp)
hoidini_test(test_engine_basics LABEL unit SOURCES unit/test_engine_basics.cpp)
hoidini_test(test_parity_optim LABEL parity SOURCES parity/test_parity_optim.cpp)
hoidini_test(test_optim LABEL unit SOURCES unit/test_optim.cpp)
hoidini_test(test_cphoi LABEL unit SOURCES unit/test_cphoi.cpp)
hoidini_test(test_cli LABEL integration SOURCES integration/test_cli.cpp)
target_compile_definitions(test_cli PRIVATE HOIDINI_CLI="$<TARGET_FILE:hoidini>")
add_dependencies(test_cli hoidini)
target_sources(hoidini_test_support PRIVATE support/body_fixture.cpp)
hoidini_test(test_rotations LABEL unit SOURCES unit/test_rotations.cpp)
hoidini_test(test_grad_body LABEL gradcheck SOURCES gradcheck/test_grad_body.cpp)
hoidini_test(test_parity_body LABEL parity SOURCES parity/test_parity_body.cpp)
hoidini_test(test_builtin_body LABEL unit SOURCES unit/test_builtin_body.cpp)
target_compile_definitions(test_builtin_body PRIVATE HOIDINI_MAKE_BODY="$<TARGET_FILE:make_body>")
add_dependencies(test_builtin_body make_body)
hoidini_test(test_geometry_mesh LABEL unit SOURCES unit/test_geometry_mesh.cpp)
hoidini_test(test_geometry_io LABEL unit SOURCES unit/test_geometry_io.cpp)
hoidini_test(test_geometry_scene LABEL unit SOURCES unit/test_geometry_scene.cpp)
hoidini_test(test_geometry_objects LABEL unit SOURCES unit/test_geometry_objects.cpp)
target_compile_definitions(test_geometry_objects PRIVATE HOIDINI_MAKE_OBJECTS="$<TARGET_FILE:make_objects>"
                           HOIDINI_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets/objects")
add_dependencies(test_geometry_objects make_objects)
hoidini_test(test_glb LABEL integration SOURCES integration/test_glb.cpp)
target_link_libraries(test_glb PRIVATE hoidini_api)
target_compile_definitions(test_glb PRIVATE HOIDINI_ASSETS_DIR="${CMAKE_SOURCE_DIR}/assets")
hoidini_test(test_smplx_loader LABEL unit SOURCES unit/test_smplx_loader.cpp)
target_compile_definitions(test_smplx_loader PRIVATE
  HOIDINI_PYTHON="${HOIDINI_PYTHON}"
  HOIDINI_REFERENCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/reference"
  HOIDINI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
hoidini_test(test_parity_smplx LABEL parity SOURCES parity/test_parity_smplx.cpp)
target_sources(hoidini_test_support PRIVATE support/motion_fixture.cpp)
hoidini_test(test_features LABEL unit SOURCES unit/test_features.cpp)
hoidini_test(test_grad_features LABEL gradcheck SOURCES gradcheck/test_grad_features.cpp)
hoidini_test(test_parity_features LABEL parity SOURCES parity/test_parity_features.cpp)
target_sources(hoidini_test_support PRIVATE support/loss_fixture.cpp)
hoidini_test(test_grad_losses LABEL gradcheck SOURCES gradcheck/test_grad_losses.cpp)
hoidini_test(test_losses LABEL unit SOURCES unit/test_losses.cpp)
target_compile_definitions(test_losses PRIVATE HOIDINI_ASSETS_DIR="${PROJECT_SOURCE_DIR}/assets/objects")
hoidini_test(test_metrics LABEL unit SOURCES unit/test_metrics.cpp)
hoidini_test(test_ik LABEL unit SOURCES unit/test_ik.cpp)
hoidini_test(test_grasp LABEL unit SOURCES unit/test_grasp.cpp)
hoidini_test(test_demo LABEL integration SOURCES integration/test_demo.cpp)
target_compile_definitions(test_demo PRIVATE HOIDINI_CLI="$<TARGET_FILE:hoidini>"
                                             HOIDINI_ASSETS_DIR="${CMAKE_SOURCE_DIR}/assets")
add_dependencies(test_demo hoidini)
hoidini_test(test_sequence LABEL unit SOURCES unit/test_sequence.cpp)
target_sources(hoidini_test_support PRIVATE support/generate_fixture.cpp)
hoidini_test(test_diffusion LABEL unit SOURCES unit/test_diffusion.cpp)
hoidini_test(test_parity_ddim LABEL parity SOURCES parity/test_parity_ddim.cpp)
hoidini_test(test_generate LABEL integration SOURCES integration/test_generate.cpp)
target_compile_definitions(test_generate PRIVATE HOIDINI_CLI="$<TARGET_FILE:hoidini>")
add_dependencies(test_generate hoidini)
target_sources(hoidini_test_support PRIVATE support/train_fixture.cpp)
hoidini_test(test_windows LABEL unit SOURCES unit/test_windows.cpp)
hoidini_test(test_trainer LABEL integration SOURCES integration/test_trainer.cpp)
target_link_libraries(test_trainer PRIVATE hoidini_api)
hoidini_test(test_train_cli LABEL integration SOURCES integration/test_train_cli.cpp)
target_compile_definitions(test_train_cli PRIVATE HOIDINI_CLI="$<TARGET_FILE:hoidini>")
add_dependencies(test_train_cli hoidini)
hoidini_test(test_embedded_model LABEL integration SOURCES integration/test_embedded_model.cpp)
target_compile_definitions(test_embedded_model PRIVATE HOIDINI_CLI="$<TARGET_FILE:hoidini>"
  HOIDINI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_embedded_model hoidini)
# The GRAB reader: twin_grab.py makes GRAB-layout files, scripts/grab_flatten.py flattens them.
target_sources(hoidini_test_support PRIVATE support/grab_fixture.cpp)
set_source_files_properties(support/grab_fixture.cpp PROPERTIES COMPILE_DEFINITIONS
  HOIDINI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
hoidini_test(test_grab_reader LABEL unit SOURCES unit/test_grab_reader.cpp)
hoidini_test(test_grab_import LABEL integration SOURCES integration/test_grab_import.cpp)
target_compile_definitions(test_grab_import PRIVATE HOIDINI_CLI="$<TARGET_FILE:hoidini>")
add_dependencies(test_grab_import hoidini)
hoidini_test(test_synth LABEL unit SOURCES unit/test_synth.cpp)
target_link_libraries(test_synth PRIVATE hoidini_api)
hoidini_test(test_synthesize_cli LABEL integration SOURCES integration/test_synthesize_cli.cpp)
target_compile_definitions(test_synthesize_cli PRIVATE HOIDINI_CLI="$<TARGET_FILE:hoidini>")
add_dependencies(test_synthesize_cli hoidini)
# The generation modes (DNO phases and baselines) on the shipped embedded model.
hoidini_test(test_dno_modes LABEL integration SOURCES integration/test_dno_modes.cpp)
target_compile_definitions(test_dno_modes PRIVATE HOIDINI_CLI="$<TARGET_FILE:hoidini>"
  HOIDINI_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(test_dno_modes hoidini)
# The job layer's request values and JSON, the data paths, and the command line's parsing and words.
hoidini_test(test_job_layer LABEL unit SOURCES unit/test_job_layer.cpp)
target_link_libraries(test_job_layer PRIVATE hoidini_cli)
# The generator in memory with a tiny model: results, hooks, checks, concurrent jobs.
hoidini_test(test_generator LABEL integration SOURCES integration/test_generator.cpp)
# The installed tree, moved and run with the source and build trees out of reach.
hoidini_test(test_install LABEL integration SOURCES integration/test_install.cpp)
target_compile_definitions(test_install PRIVATE HOIDINI_CMAKE="${CMAKE_COMMAND}" HOIDINI_BUILD_DIR="${CMAKE_BINARY_DIR}")
add_dependencies(test_install hoidini hoidini-server)
# The quality checks on hand-made motions (issue 16).
hoidini_test(test_checks LABEL unit SOURCES unit/test_checks.cpp)
hoidini_test(test_realism LABEL unit SOURCES unit/test_realism.cpp)
hoidini_test(test_prompt_reading LABEL unit SOURCES unit/test_prompt_reading.cpp)
hoidini_test(test_prompt_goals LABEL unit SOURCES unit/test_prompt_goals.cpp)
# api/openapi.yaml linted by the Redocly CLI pinned in tests/openapi (npm ci by scripts/install-deps).
add_test(NAME openapi_lint COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/openapi/lint.sh)
set_tests_properties(openapi_lint PROPERTIES LABELS unit TIMEOUT 120)
# hoidini-server end to end (tests/server, pytest): the real binary and its embedded model on
# loopback, one job at a time on one thread (the cores lock keeps other timing-sensitive tests
# off the machine meanwhile). pytest's exit code 5 (no tests collected) fails the test like any
# other non-zero code. Needs Debian's python3-pytest, -requests, -jsonschema, -yaml,
# -prometheus-client and prometheus (scripts/install-deps).
add_test(NAME server_pytest
         COMMAND ${HOIDINI_PYTHON} -m pytest -q -x ${CMAKE_CURRENT_SOURCE_DIR}/server)
set_tests_properties(server_pytest PROPERTIES
  ENVIRONMENT "HOIDINI_SERVER=$<TARGET_FILE:hoidini-server>;HOIDINI_CLI=$<TARGET_FILE:hoidini>"
  LABELS integration PROCESSORS 2 RESOURCE_LOCK cores TIMEOUT 900)
# Building this target builds what the suite runs.
add_custom_target(server_pytest_binaries ALL)
add_dependencies(server_pytest_binaries hoidini-server hoidini)
# The container and its monitoring (tests/docker, docs/deploy.md): the Prometheus config and alert
# rules (promtool), every query of the Grafana dashboard against a real Prometheus scraping the real
# server, and the image built from the installed tree and run with podman. Needs prometheus,
# docker-compose, podman, runc and mmdebstrap (scripts/install-deps).
add_test(NAME docker_monitoring_files
         COMMAND ${HOIDINI_PYTHON} -m pytest -q ${CMAKE_CURRENT_SOURCE_DIR}/docker/test_prometheus_files.py)
set_tests_properties(docker_monitoring_files PROPERTIES LABELS unit TIMEOUT 120)
add_test(NAME docker_dashboard_queries
         COMMAND ${HOIDINI_PYTHON} -m pytest -q ${CMAKE_CURRENT_SOURCE_DIR}/docker/test_dashboard_queries.py)
set_tests_properties(docker_dashboard_queries PROPERTIES
  ENVIRONMENT "HOIDINI_SERVER=$<TARGET_FILE:hoidini-server>"
  LABELS integration PROCESSORS 2 RESOURCE_LOCK cores TIMEOUT 300)
add_test(NAME docker_container
         COMMAND ${HOIDINI_PYTHON} -m pytest -q ${CMAKE_CURRENT_SOURCE_DIR}/docker/test_container.py)
set_tests_properties(docker_container PROPERTIES
  ENVIRONMENT "HOIDINI_BUILD_DIR=${CMAKE_BINARY_DIR}"
  LABELS integration PROCESSORS 2 RESOURCE_LOCK cores TIMEOUT 900)
# The web page (client/web, docs/web-client.md): its API client and the page in Debian's Chromium
# (playwright-core of tests/js), both against the real server and its embedded model, one job at a
# time on one thread. Needs chromium and npm ci in tests/js and client/web (scripts/install-deps).
add_test(NAME web_client COMMAND node --test ${CMAKE_CURRENT_SOURCE_DIR}/web/client.test.mjs)
set_tests_properties(web_client PROPERTIES
  ENVIRONMENT "HOIDINI_SERVER=$<TARGET_FILE:hoidini-server>"
  LABELS integration PROCESSORS 2 RESOURCE_LOCK cores TIMEOUT 300)
# scripts/render-glb's views (front, side, hand) on a demo animation's GLB, in Debian's Chromium.
add_test(NAME render_glb_views COMMAND node --test ${CMAKE_CURRENT_SOURCE_DIR}/js/render_glb.test.mjs)
set_tests_properties(render_glb_views PROPERTIES
  ENVIRONMENT "HOIDINI_CLI=$<TARGET_FILE:hoidini>"
  LABELS integration TIMEOUT 300)
add_test(NAME web_page COMMAND node --test ${CMAKE_CURRENT_SOURCE_DIR}/web/page.test.mjs)
set_tests_properties(web_page PROPERTIES
  ENVIRONMENT "HOIDINI_SERVER=$<TARGET_FILE:hoidini-server>"
  LABELS integration PROCESSORS 2 RESOURCE_LOCK cores TIMEOUT 300)
