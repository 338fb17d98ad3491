# Command-line clients; one folder per tool, each with at most one library target; cli holds
# the command-line reading that the tools share.
foreach(tool cli wsclient plot sim eval track replay loadgen)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${tool}/CMakeLists.txt)
    add_subdirectory(${tool})
  endif()
endforeach()
