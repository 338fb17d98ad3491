# REST query benchmark against a real pdr-server process (the query figures of docs/performance.md).
# Run by hand: build/release/tests/bench/rest/pdr_rest_bench
add_executable(pdr_rest_bench
  rest_bench.cpp
  ${PROJECT_SOURCE_DIR}/tests/integration/process.cpp
  ${PROJECT_SOURCE_DIR}/tests/integration/http_client.cpp)
target_include_directories(pdr_rest_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/integration)
# pdr::wsclient brings Beast and Asio compiled once (http_client.cpp uses their headers).
target_link_libraries(pdr_rest_bench PRIVATE pdr_test_support pdr::wsclient pdr::sim pdr::proto
                      benchmark::benchmark nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(pdr_rest_bench PRIVATE PDR_SERVER_EXE="$<TARGET_FILE:pdr-server>")
add_dependencies(pdr_rest_bench pdr-server)
