cmake_minimum_required(VERSION 3.25)
project(driftwatch VERSION 0.1.0 LANGUAGES CXX C)

# Data flow is the folder layout: hal/ (frames in) -> core/ (estimates, model, health) -> hal/ (frames out).
# firmware/ wires them for the controller, host-sim/ for the host. core/ depends on nothing of ours.

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# One setting finds the measured/reference data (never copied into the repo).
if(DEFINED ENV{DRIFTWATCH_DATA})
  set(_dw_data_default "$ENV{DRIFTWATCH_DATA}")
else()
  get_filename_component(_dw_data_default "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
endif()
set(DRIFTWATCH_DATA "${_dw_data_default}" CACHE PATH "Folder with measured recordings and reference results")

option(DRIFTWATCH_BARE_METAL "Build only the fixed-point core (no OS, no Eigen)" OFF)
option(DRIFTWATCH_TESTS "Build the tests" ON)
option(DRIFTWATCH_BENCH "Build Google Benchmark targets" ON)
option(DRIFTWATCH_SANITIZE "Build with ASan+UBSan" OFF)
option(DRIFTWATCH_FUZZ "Build libFuzzer targets (clang)" OFF)
set(DRIFTWATCH_SF_MAX_ORDER 4 CACHE STRING "Highest structure-function order compiled into the core (1..4)")

set(DRIFTWATCH_WARNINGS -Wall -Wextra -Wconversion -Wsign-conversion -Wshadow -Werror)
if(DRIFTWATCH_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

# The version every tool prints for --version: one string, from project(VERSION) above.
configure_file(cmake/version.hpp.in ${PROJECT_BINARY_DIR}/generated/driftwatch_version.hpp @ONLY)
add_library(driftwatch_version INTERFACE)
target_include_directories(driftwatch_version INTERFACE ${PROJECT_BINARY_DIR}/generated)

# Before any subdirectory, so that every folder's tests (incl. fuzz/, added from firmware/) reach ctest.
enable_testing()
add_subdirectory(core)
if(NOT DRIFTWATCH_BARE_METAL)
  foreach(dir common hal host-sim firmware)
    add_subdirectory(${dir})
  endforeach()
  if(DRIFTWATCH_TESTS)
    add_subdirectory(tests)
  endif()
  if(DRIFTWATCH_BENCH)
    add_subdirectory(bench)
  endif()
else()
  add_subdirectory(firmware/baremetal)
endif()
