# pdr-replay: stream a recording CSV to pdr-server and collect the poses it sends back.
# The library holds everything but main(), so tests can drive pdr::replay::run in-process.
add_library(pdr_replay
  src/replay_options.cpp
  src/stream_session.cpp
  src/replay_run.cpp
)
add_library(pdr::replay ALIAS pdr_replay)
target_include_directories(pdr_replay PUBLIC include PRIVATE src)
target_link_libraries(pdr_replay PUBLIC pdr::cli pdr::core pdr::proto PRIVATE pdr::wsclient)

add_executable(pdr-replay src/main.cpp)
target_link_libraries(pdr-replay PRIVATE pdr::replay)
