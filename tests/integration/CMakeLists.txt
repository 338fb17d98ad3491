# Integration tests: real WebSocket clients (pdr::wsclient) against real processes.
# One binary; the tests that need pdr-server are built only once that target exists.
set(integration_sources process.cpp process_test.cpp wsclient_test.cpp)
if(TARGET pdr-server)
  list(APPEND integration_sources
    server_process.cpp
    protocol_client.cpp
    session_test.cpp
    resume_test.cpp
    bad_input_test.cpp
    hostile_stream_test.cpp
    limits_test.cpp
    shutdown_test.cpp
    live_test.cpp
    replay_test.cpp
    loadgen_test.cpp
    http_client.cpp
    rest_support.cpp
    trajectory_compare.cpp
    phone_test.cpp
    rest_test.cpp
    rest_routes_test.cpp
    durability_test.cpp
    crash_rounds_test.cpp
    device_clock_test.cpp
    full_disk_test.cpp
    sigterm_load_test.cpp
    database_file_test.cpp
    flood_test.cpp
    ack_interval_test.cpp
    log_test.cpp
    auth_default_test.cpp)
endif()
add_executable(pdr_integration_tests ${integration_sources})
target_include_directories(pdr_integration_tests PRIVATE ../support)
target_link_libraries(pdr_integration_tests PRIVATE pdr_test_support)
target_link_libraries(pdr_integration_tests PRIVATE
  pdr::wsclient pdr::proto pdr::core pdr::sim GTest::gtest_main Threads::Threads
  nlohmann_json::nlohmann_json)
target_compile_definitions(pdr_integration_tests PRIVATE PDR_DATASETS_DIR="${PDR_DATASETS_DIR}"
  PDR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
foreach(tool server replay track loadgen)
  if(TARGET pdr-${tool})
    string(TOUPPER ${tool} upper)
    target_compile_definitions(pdr_integration_tests PRIVATE
      PDR_${upper}_EXE="$<TARGET_FILE:pdr-${tool}>")
    add_dependencies(pdr_integration_tests pdr-${tool})
  endif()
endforeach()
include(GoogleTest)
gtest_discover_tests(pdr_integration_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
