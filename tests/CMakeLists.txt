add_subdirectory(support)

# Unit tests: every tests/unit/**/*.cpp joins one GoogleTest binary, discovered by ctest. The
# folders mirror the libraries (unit/core/, proto/, storage/, server/, clients/).
file(GLOB_RECURSE unit_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(pdr_unit_tests ${unit_sources})
# core/src, proto/src: unit tests also check internal modules (Jacobians, detector, calibration;
# the fast JSON samples decoder against the DOM one).
target_include_directories(pdr_unit_tests PRIVATE support ${PROJECT_SOURCE_DIR}/core/src
  ${PROJECT_SOURCE_DIR}/proto/src)
target_link_libraries(pdr_unit_tests PRIVATE pdr::core pdr::proto Eigen3::Eigen GTest::gtest_main)
target_compile_definitions(pdr_unit_tests PRIVATE
  PDR_DATASETS_DIR="${PDR_DATASETS_DIR}"
  PDR_TEST_DATA_DIR="${CMAKE_CURRENT_SOURCE_DIR}/data")
# Client libraries and executables the tests drive (paths passed as PDR_<NAME>_EXE).
foreach(lib plot sim eval track)
  if(TARGET pdr::${lib})
    target_link_libraries(pdr_unit_tests PRIVATE pdr::${lib})
  endif()
  if(TARGET pdr-${lib})
    string(TOUPPER ${lib} upper)
    target_compile_definitions(pdr_unit_tests PRIVATE PDR_${upper}_EXE="$<TARGET_FILE:pdr-${lib}>")
    add_dependencies(pdr_unit_tests pdr-${lib})
  endif()
endforeach()
if(TARGET pdr::storage)
  target_link_libraries(pdr_unit_tests PRIVATE pdr::storage)
endif()
if(TARGET pdr::server)
  # server/src: the options table, the session pipeline and the REST route table are internal
  # modules too; the route table is checked against docs/openapi.json.
  target_include_directories(pdr_unit_tests PRIVATE ${PROJECT_SOURCE_DIR}/server/src)
  target_link_libraries(pdr_unit_tests PRIVATE pdr::server nlohmann_json::nlohmann_json)
  target_compile_definitions(pdr_unit_tests PRIVATE PDR_OPENAPI_FILE="${PROJECT_SOURCE_DIR}/docs/openapi.json")
endif()
# docs/deployment.md's configuration table is what pdr-server prints (cmake/options-doc.cmake
# with -DUPDATE=ON rewrites it).
if(TARGET pdr-server)
  add_test(NAME options_doc COMMAND ${CMAKE_COMMAND} -DPDR_SERVER=$<TARGET_FILE:pdr-server>
           -DDOC=${PROJECT_SOURCE_DIR}/docs/deployment.md -P ${PROJECT_SOURCE_DIR}/cmake/options-doc.cmake)
endif()
if(TARGET pdr::web_assets)
  target_link_libraries(pdr_unit_tests PRIVATE pdr::web_assets)
endif()
target_link_libraries(pdr_unit_tests PRIVATE pdr_test_support)
include(GoogleTest)
gtest_discover_tests(pdr_unit_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/integration/CMakeLists.txt)
  add_subdirectory(integration)
endif()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/browser/CMakeLists.txt)
  add_subdirectory(browser)
endif()

add_subdirectory(docs)

if(PDR_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
