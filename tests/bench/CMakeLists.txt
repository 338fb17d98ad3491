# Benchmarks (Google Benchmark). Run by hand: build/release/tests/bench/pdr_bench
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(NOT bench_sources)
  return()
endif()
add_executable(pdr_bench ${bench_sources})
# proto/src: proto_bench.cpp times the fast JSON samples decoder against the DOM one.
target_include_directories(pdr_bench PRIVATE ../support ${PROJECT_SOURCE_DIR}/proto/src)
target_link_libraries(pdr_bench PRIVATE pdr_test_support pdr::core pdr::proto pdr::track Eigen3::Eigen
  benchmark::benchmark)
if(TARGET pdr::sim)
  target_link_libraries(pdr_bench PRIVATE pdr::sim)
endif()
if(TARGET pdr::storage)
  # benchmark_main is a static archive: its main() is linked only if no bench file has one.
  target_link_libraries(pdr_bench PRIVATE pdr::storage benchmark::benchmark_main)
endif()
target_compile_definitions(pdr_bench PRIVATE PDR_DATASETS_DIR="${PDR_DATASETS_DIR}")

# The REST query benchmark starts a real pdr-server; off by default until it has been run on a
# quiet machine (-DPDR_BUILD_REST_BENCH=ON).
option(PDR_BUILD_REST_BENCH "Build tests/bench/rest (REST query benchmark against pdr-server)" OFF)
if(PDR_BUILD_REST_BENCH AND TARGET pdr-server AND TARGET pdr::wsclient AND TARGET pdr::sim)
  add_subdirectory(rest)
endif()

# The transport floor beside pdr-server (tests/bench/session_cost.sh).
add_subdirectory(sink)
