# pdr::server: WebSocket ingest, live estimators and subscribers, /healthz and /metrics.
# The library holds everything but main(), so unit tests drive config, session state and the
# store without sockets.
find_package(Boost 1.81 REQUIRED CONFIG)
# The web viewer's files, embedded at build time (pdr::web_assets, served at /).
add_subdirectory(web)

# docs/openapi.json is embedded at build time (served at /v1/openapi.json); editing it re-runs
# CMake, so the served document is always the one in the repository.
set(openapi_file ${PROJECT_SOURCE_DIR}/docs/openapi.json)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${openapi_file})
file(READ ${openapi_file} PDR_OPENAPI_JSON)
configure_file(src/rest/openapi_document.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/openapi_document.cpp @ONLY)

add_library(pdr_server
  ${CMAKE_CURRENT_BINARY_DIR}/openapi_document.cpp
  src/auth.cpp
  src/failure_limiter.cpp
  src/config.cpp
  src/log.cpp
  src/metrics.cpp
  src/options.cpp
  src/server.cpp
  src/token_command.cpp
  # net/: accepting, HTTP and WebSocket connections, Beast compiled once
  src/net/beast_impl.cpp
  src/net/corked_stream.cpp
  src/net/http_session.cpp
  src/net/http_target.cpp
  src/net/ws_connection.cpp
  # stream/: device and live connections, sessions and their stores, Sensor Logger push
  src/stream/device_connection.cpp
  src/stream/ingest_pipeline.cpp
  src/stream/live_connection.cpp
  src/stream/sensor_logger_push.cpp
  src/stream/session.cpp
  src/stream/session_registry.cpp
  src/stream/session_restore.cpp
  src/stream/session_state.cpp
  src/stream/session_store.cpp
  src/stream/storage_session_store.cpp
  src/stream/stored_settings.cpp
  # rest/: the REST API's route table, handlers, formats and upload bodies
  src/rest/rest_api.cpp
  src/rest/rest_data.cpp
  src/rest/rest_health.cpp
  src/rest/rest_sessions.cpp
  src/rest/rest_tokens.cpp
  src/rest/rest_trajectory.cpp
  src/rest/routes.cpp
  src/rest/time_text.cpp
  src/rest/trajectory_formats.cpp
  src/rest/upload_body.cpp
)
add_library(pdr::server ALIAS pdr_server)
# No public headers: the only users are pdr-server's main() and the unit tests, which include
# server/src themselves. Everything stays internal, free to change.
target_include_directories(pdr_server PRIVATE src)
target_link_libraries(pdr_server PUBLIC pdr::core pdr::proto pdr::storage
                      PRIVATE Boost::headers Threads::Threads nlohmann_json::nlohmann_json pdr::web_assets)
# Beast and Asio are compiled once, in src/net/beast_impl.cpp. The definitions are PRIVATE:
# only net/ and the files that need a socket include Boost.
target_compile_definitions(pdr_server PRIVATE
  BOOST_BEAST_SEPARATE_COMPILATION
  BOOST_ASIO_SEPARATE_COMPILATION
  BOOST_ASIO_NO_DEPRECATED)

add_executable(pdr-server src/main.cpp)
target_include_directories(pdr-server PRIVATE src)  # server.h, token_command.h: internal
target_link_libraries(pdr-server PRIVATE pdr::server)
