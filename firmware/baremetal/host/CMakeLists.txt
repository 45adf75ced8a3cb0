# Host programs the Cortex-M4 tree needs at build time (configured by firmware/baremetal/CMakeLists.txt as an
# external project with the host's compiler): write_monitor_stream_log writes the golden stream as a candump
# log, stream_to_cpp converts a log into the recorded stream linked into the image. Both use the host's
# hal/candump.cpp, the parser of `driftwatch --replay`.
cmake_minimum_required(VERSION 3.16)
project(driftwatch_baremetal_host_tools CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT DRIFTWATCH_SOURCE_DIR)
  message(FATAL_ERROR "DRIFTWATCH_SOURCE_DIR: the driftwatch source tree")
endif()
set(_src ${DRIFTWATCH_SOURCE_DIR})
add_library(host_candump STATIC ${_src}/hal/candump.cpp ${_src}/core/protocol/native.cpp)
target_include_directories(host_candump PUBLIC ${_src}/hal ${_src}/core)
target_compile_options(host_candump PUBLIC -Wall -Wextra -Werror)
add_executable(write_monitor_stream_log ${_src}/tests/cross/write_monitor_stream_log.cpp)
target_include_directories(write_monitor_stream_log PRIVATE ${_src}/tests/cross)
target_link_libraries(write_monitor_stream_log PRIVATE host_candump)
add_executable(stream_to_cpp stream_to_cpp.cpp)
target_include_directories(stream_to_cpp PRIVATE ${_src}/firmware/baremetal)
target_link_libraries(stream_to_cpp PRIVATE host_candump)
