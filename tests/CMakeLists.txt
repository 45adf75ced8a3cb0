# Catch2 v2 (Debian). We use our own main (Catch2WithMain is x86-only), so cross builds work.
find_package(Catch2 2 REQUIRED)
include(Catch)

add_library(driftwatch_test_main STATIC main.cpp)
target_link_libraries(driftwatch_test_main PUBLIC Catch2::Catch2)
target_compile_definitions(driftwatch_test_main PUBLIC
  DRIFTWATCH_DATA_DIR="${DRIFTWATCH_DATA}"
  DRIFTWATCH_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  DRIFTWATCH_BINARY_DIR="${PROJECT_BINARY_DIR}")
target_include_directories(driftwatch_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# Cross builds: tests that start driftlab/driftsim run them under the test's own emulator (tool_command.hpp).
if(CMAKE_CROSSCOMPILING AND CMAKE_CROSSCOMPILING_EMULATOR)
  set(_tool_emulator "")
  foreach(_word IN LISTS CMAKE_CROSSCOMPILING_EMULATOR)
    string(APPEND _tool_emulator "'${_word}' ")
  endforeach()
  target_compile_definitions(driftwatch_test_main PUBLIC "DRIFTWATCH_TOOL_EMULATOR=\"${_tool_emulator}\"")
endif()

# driftwatch_add_test(name SOURCES ... LIBS ... [LABELS ...])
# A library of ours (driftwatch_*) or an imported one (X::Y) that does not exist is a configure error, so a
# test can never disappear, or fall back to a bare -l flag, silently.
function(driftwatch_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LABELS" ${ARGN})
  foreach(_lib IN LISTS T_LIBS)
    if((_lib MATCHES "^driftwatch_" OR _lib MATCHES "::") AND NOT TARGET ${_lib})
      message(FATAL_ERROR "test ${name}: library ${_lib} is not defined")
    endif()
  endforeach()
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE driftwatch_test_main ${T_LIBS})
  target_compile_options(${name} PRIVATE ${DRIFTWATCH_WARNINGS})
  set(_labels unit)
  if(T_LABELS)
    set(_labels ${T_LABELS})
  endif()
  catch_discover_tests(${name} TEST_LIST ${name}_TESTS ENVIRONMENT "DRIFTWATCH_DATA=${DRIFTWATCH_DATA}")
  # Labels: Catch2 v2's discovery cannot pass a list value through PROPERTIES, so a second include file
  # (run after the discovered tests exist) labels every test of this binary.
  set(_label_file "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake")
  file(WRITE "${_label_file}"
       "if(DEFINED ${name}_TESTS)\n  set_tests_properties(\${${name}_TESTS} PROPERTIES LABELS \"${_labels}\" ENVIRONMENT \"DRIFTWATCH_DATA=${DRIFTWATCH_DATA}\")\nendif()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${_label_file}")
endfunction()

# Each area owns a subfolder with its own CMakeLists.txt.
file(GLOB _test_dirs LIST_DIRECTORIES true RELATIVE ${CMAKE_CURRENT_SOURCE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/*)
list(SORT _test_dirs)
foreach(d ${_test_dirs})
  if(NOT IS_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/${d})
    continue()
  endif()
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${d}/CMakeLists.txt)
    message(FATAL_ERROR "tests/${d} has no CMakeLists.txt: its tests would not run")
  endif()
  add_subdirectory(${d})
endforeach()
