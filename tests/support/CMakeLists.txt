# pdr_test_support: fixtures shared by the unit and integration tests (Sensor Logger files,
# zip archives). Header-only helpers (datasets.h) live here too.
find_package(ZLIB REQUIRED)
add_library(pdr_test_support STATIC sensor_logger_files.cpp)
target_include_directories(pdr_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pdr_test_support PUBLIC pdr::core PRIVATE ZLIB::ZLIB)
