# hoidini_server: the HTTP job service over the job layer (docs/http-api.md); hoidini-server is its
# main(). Only this folder includes cpp-httplib (Debian's compiled 0.11.4: its pkg-config flags carry
# the OpenSSL/zlib/Brotli defines that change its class layouts) and prometheus-cpp.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
find_package(prometheus-cpp REQUIRED CONFIG)   # no version: the package ships no version file
find_package(OpenSSL REQUIRED)                 # the webhooks' HMAC-SHA256 (httplib links it already)

add_library(hoidini_server STATIC
  job.cpp
  log.cpp
  job_store.cpp
  mesh_store.cpp
  webhook.cpp
  metrics.cpp
  job_queue.cpp
  worker.cpp
  http_reply.cpp
  service.cpp
  routes_system.cpp
  routes_jobs.cpp
  routes_stream.cpp
  routes_files.cpp
  web_files.cpp
  routes_web.cpp)
target_include_directories(hoidini_server PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(hoidini_server PUBLIC hoidini_api hoidini_core PkgConfig::HTTPLIB prometheus-cpp::core
                      OpenSSL::Crypto PRIVATE hoidini_options)
set_source_files_properties(service.cpp routes_system.cpp PROPERTIES COMPILE_DEFINITIONS
  HOIDINI_VERSION="${PROJECT_VERSION}")

add_executable(hoidini-server main.cpp)
target_link_libraries(hoidini-server PRIVATE hoidini_server hoidini_args hoidini_options)
install(TARGETS hoidini-server RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
