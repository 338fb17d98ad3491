# pdr::sim: synthetic foot-mounted walks with exact truth; pdr-sim writes them as recording CSV.
add_library(pdr_sim
  src/foot_walk.cpp
  src/gait.cpp
  src/imu_errors.cpp
  src/cli.cpp
  src/handheld_walk.cpp
  src/handheld_path.cpp
  src/handheld_cli.cpp
)
add_library(pdr::sim ALIAS pdr_sim)
target_include_directories(pdr_sim PUBLIC include PRIVATE src)
# pdr::core only for the plain types in its headers; Eigen stays private.
target_link_libraries(pdr_sim PUBLIC pdr::core PRIVATE pdr::cli pdr::proto Eigen3::Eigen)

add_executable(pdr-sim src/main.cpp)
target_link_libraries(pdr-sim PRIVATE pdr::sim)
