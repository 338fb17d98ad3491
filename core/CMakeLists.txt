# pdr::core: the estimator. Pure: no I/O, clocks or threads.
add_library(pdr_core
  src/estimator.cpp
  src/calibration.cpp
  src/zero_velocity_detector.cpp
  src/strapdown.cpp
  src/error_state_ekf.cpp
  src/seed_tracker.cpp
  src/step_counter.cpp
  src/handheld_tracker.cpp
  src/step_detector.cpp
  src/attitude_filter.cpp
  src/carry_mode.cpp
)
add_library(pdr::core ALIAS pdr_core)
target_include_directories(pdr_core PUBLIC include PRIVATE src)
# Eigen stays private: public headers use pdr::Vec3 / pdr::Quat.
target_link_libraries(pdr_core PRIVATE Eigen3::Eigen)
