# pdr-track: replay a recording through the estimator, trajectory CSV on stdout.
# The library holds everything but main(), so tests drive pdr::track::run in-process.
add_library(pdr_track
  src/track_options.cpp
  src/track_run.cpp
  src/track_plot.cpp
)
add_library(pdr::track ALIAS pdr_track)
target_include_directories(pdr_track PUBLIC include)
target_link_libraries(pdr_track PUBLIC pdr::cli pdr::core pdr::proto)
# --plot: the SVG writer, and eval's heading fit to lay the truth beside the estimate.
target_link_libraries(pdr_track PRIVATE pdr::plot pdr::eval)

add_executable(pdr-track src/main.cpp)
target_link_libraries(pdr-track PRIVATE pdr::track)
