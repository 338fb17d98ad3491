# pdr-bench-sink: the transport floor for tests/bench/session_cost.sh (a bare Beast WebSocket
# server that acknowledges every frame and does nothing else).
find_package(Boost 1.81 CONFIG)
if(NOT Boost_FOUND)
  return()
endif()
add_executable(pdr-bench-sink sink_main.cpp)
target_link_libraries(pdr-bench-sink PRIVATE pdr::proto Boost::headers Threads::Threads)
