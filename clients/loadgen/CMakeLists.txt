# pdr-loadgen: many simulated foot-mounted devices streaming to pdr-server at once.
add_library(pdr_loadgen
  src/loadgen_options.cpp
  src/device.cpp
  src/pacer.cpp
  src/stats.cpp
  src/hot_messages.cpp
  src/loadgen_run.cpp
)
add_library(pdr::loadgen ALIAS pdr_loadgen)
target_include_directories(pdr_loadgen PUBLIC include PRIVATE src)
target_link_libraries(pdr_loadgen PUBLIC pdr::cli pdr::core PRIVATE pdr::proto pdr::sim pdr::wsclient Threads::Threads)

add_executable(pdr-loadgen src/main.cpp)
target_link_libraries(pdr-loadgen PRIVATE pdr::loadgen)
