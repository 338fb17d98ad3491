# pdr::proto: wire and file formats, pure codecs.
add_library(pdr_proto
  src/recording_csv.cpp
  src/resample.cpp
  src/trajectory_csv.cpp
  src/shortest_double.cpp
  src/stream_messages.cpp
  src/binary_frame.cpp
  src/json_encode.cpp
  src/json_decode_client.cpp
  src/json_samples_fast.cpp
  src/json_decode_server.cpp
  src/pedometer_log.cpp
  src/sensor_logger_push.cpp
  src/sensor_logger_assembler.cpp
  src/sensor_logger_export.cpp
  src/zip_archive.cpp
  src/phyphox_table.cpp
  src/phyphox_export.cpp
)
add_library(pdr::proto ALIAS pdr_proto)
target_include_directories(pdr_proto PUBLIC include)
target_link_libraries(pdr_proto PUBLIC pdr::core)
# nlohmann-json stays behind the stream codecs: no public header includes it.
target_link_libraries(pdr_proto PRIVATE nlohmann_json::nlohmann_json)
# zlib inflates the deflate entries of Sensor Logger's zip exports.
find_package(ZLIB REQUIRED)
target_link_libraries(pdr_proto PRIVATE ZLIB::ZLIB)
