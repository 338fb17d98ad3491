# pdr_test_support: fixtures shared by the unit and integration tests and the benchmarks
# (Sensor Logger files, zip archives, temporary folders, reading SVGs back, a real PostgreSQL
# server on a free port). Header-only helpers live here too (datasets.h; expect_same.h;
# store_fixtures.h and store_backends.h, for targets that link pdr::storage).
find_package(ZLIB REQUIRED)
add_library(pdr_test_support STATIC sensor_logger_files.cpp svg_reading.cpp temp_dir.cpp
  postgres_server.cpp)
target_include_directories(pdr_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(pdr_test_support PUBLIC pdr::core PRIVATE ZLIB::ZLIB)
