# Bare-metal Cortex-M4F example (configure with toolchains/arm-none-eabi-cortex-m4.cmake and
# -DDRIFTWATCH_BARE_METAL=ON, or `cmake --preset cortex-m4`). Four images, each linked with startup.cpp
# and mps2_an386.ld, each checked after the link for heap/new/__cxa_* symbols (the build fails if found):
#   driftwatch_baremetal  the example: 3 axes streamed through the estimator in static storage
#   golden_cm4            tests/cross' golden workload, compared with the digests checked in from x86-64
#   monitor_cm4           the whole core monitor on a recorded stream (tests/cross' golden frame stream as a
#                         candump log, converted at build time into an array in flash): its output frames'
#                         digest against the one recorded on x86-64 (which `driftwatch --replay` of the same
#                         log also sends), state bytes, instructions per sample
#   alloc_probe           a negative control that uses malloc/new (its check is a test expected to fail)
# Under qemu-system-arm (Debian package), ctest runs the example, golden_cm4, monitor_cm4 and the negative control:
#   ctest --test-dir <build>/firmware/baremetal
if(NOT CMAKE_CROSSCOMPILING OR NOT CMAKE_SYSTEM_PROCESSOR STREQUAL "cortex-m4")
  message(STATUS "firmware/baremetal: needs toolchains/arm-none-eabi-cortex-m4.cmake; skipped")
  return()
endif()

set(_dw_ld ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an386.ld)
set(_dw_check ${CMAKE_CURRENT_SOURCE_DIR}/check_image.cmake)

function(driftwatch_baremetal_image name)
  cmake_parse_arguments(I "NO_CHECK" "" "SOURCES;LIBS;INCLUDES" ${ARGN})
  add_executable(${name} ${I_SOURCES} startup.cpp)
  set_target_properties(${name} PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${_dw_ld})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${I_INCLUDES})
  target_link_libraries(${name} PRIVATE driftwatch_core_headers ${I_LIBS})
  target_compile_options(${name} PRIVATE ${DRIFTWATCH_WARNINGS})
  # -nostartfiles: our startup.cpp is the only start-up code (no crt0, no newlib init or atexit).
  target_link_options(${name} PRIVATE -T${_dw_ld} -nostartfiles -Wl,-Map=$<TARGET_FILE:${name}>.map
                      -Wl,--print-memory-usage)
  add_custom_command(TARGET ${name} POST_BUILD
    COMMAND ${DRIFTWATCH_SIZE} $<TARGET_FILE:${name}>
    COMMENT "text/data/bss of ${name}" VERBATIM)
  if(NOT I_NO_CHECK)
    # A stamp, not a POST_BUILD step: if the check fails there is no stamp, so every build fails again.
    set(_stamp ${CMAKE_CURRENT_BINARY_DIR}/${name}.image-check.ok)
    add_custom_command(OUTPUT ${_stamp}
      COMMAND ${CMAKE_COMMAND} -E rm -f ${_stamp}
      COMMAND ${CMAKE_COMMAND} -DNM=${DRIFTWATCH_NM} -DIMAGE=$<TARGET_FILE:${name}> -DSTAMP=${_stamp}
              -P ${_dw_check}
      DEPENDS ${name} ${_dw_check}
      COMMENT "image check (no malloc/free/new/__cxa_*): ${name}" VERBATIM)
    add_custom_target(${name}_image_check ALL DEPENDS ${_stamp})
  endif()
endfunction()

# Every static library of the bare-metal core gets the same check, so a heap or exception dependency fails
# the build even before an image links it (an image with --gc-sections only pulls in what it calls).
get_property(_dw_core_dirs DIRECTORY ${PROJECT_SOURCE_DIR}/core PROPERTY SUBDIRECTORIES)
set(_dw_core_libs "")
foreach(_d IN LISTS _dw_core_dirs)
  get_property(_dw_targets DIRECTORY ${_d} PROPERTY BUILDSYSTEM_TARGETS)
  foreach(_t IN LISTS _dw_targets)
    get_target_property(_type ${_t} TYPE)
    if(_type STREQUAL "STATIC_LIBRARY")
      list(APPEND _dw_core_libs ${_t})
      set(_stamp ${CMAKE_CURRENT_BINARY_DIR}/${_t}.lib-check.ok)
      add_custom_command(OUTPUT ${_stamp}
        COMMAND ${CMAKE_COMMAND} -E rm -f ${_stamp}
        COMMAND ${CMAKE_COMMAND} -DNM=${DRIFTWATCH_NM} -DIMAGE=$<TARGET_FILE:${_t}> -DSTAMP=${_stamp} -P ${_dw_check}
        DEPENDS ${_t} ${_dw_check}
        COMMENT "library check (no malloc/free/new/__cxa_*): ${_t}" VERBATIM)
      add_custom_target(${_t}_lib_check ALL DEPENDS ${_stamp})
    endif()
  endforeach()
endforeach()
message(STATUS "firmware/baremetal: bare-metal core libraries checked for heap/new/__cxa_*: ${_dw_core_libs}")

driftwatch_baremetal_image(driftwatch_baremetal SOURCES main.cpp LIBS driftwatch_sf)
driftwatch_baremetal_image(golden_cm4 SOURCES golden_cm4.cpp LIBS driftwatch_sf
  INCLUDES ${PROJECT_SOURCE_DIR}/tests/cross)
# monitor_cm4's recorded stream: the golden monitor stream written as a candump log and converted into an array
# by two host programs (host/CMakeLists.txt, built with the host's compiler as an external project; both use
# hal/candump.cpp, the parser of `driftwatch --replay`).
include(ExternalProject)
find_program(DRIFTWATCH_HOST_CXX NAMES c++ g++ clang++ DOC "the host's C++ compiler (build-time tools of the images)")
if(NOT DRIFTWATCH_HOST_CXX)
  message(FATAL_ERROR "firmware/baremetal: no host C++ compiler (c++, g++, clang++) for the recorded stream's converter")
endif()
set(_dw_host ${CMAKE_CURRENT_BINARY_DIR}/host)
set(_dw_host_args -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_COMPILER=${DRIFTWATCH_HOST_CXX} -DDRIFTWATCH_SOURCE_DIR=${PROJECT_SOURCE_DIR})
if(CMAKE_CXX_COMPILER_LAUNCHER)
  list(APPEND _dw_host_args -DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER})
endif()
ExternalProject_Add(baremetal_host_tools
  SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/host
  BINARY_DIR ${_dw_host}
  CMAKE_ARGS ${_dw_host_args}
  INSTALL_COMMAND ""
  BUILD_ALWAYS ON  # this tree does not see the tools' sources (hal/candump.cpp, ...): their own build decides
  BUILD_BYPRODUCTS ${_dw_host}/write_monitor_stream_log ${_dw_host}/stream_to_cpp)
set(_dw_stream_log ${CMAKE_CURRENT_BINARY_DIR}/monitor_stream.log)
set(_dw_stream_cpp ${CMAKE_CURRENT_BINARY_DIR}/monitor_stream_frames.cpp)
add_custom_command(OUTPUT ${_dw_stream_log}
  COMMAND ${_dw_host}/write_monitor_stream_log ${_dw_stream_log}
  DEPENDS baremetal_host_tools ${_dw_host}/write_monitor_stream_log
  COMMENT "golden monitor stream as a candump log" VERBATIM)
add_custom_command(OUTPUT ${_dw_stream_cpp}
  COMMAND ${_dw_host}/stream_to_cpp ${_dw_stream_log} ${_dw_stream_cpp}
  DEPENDS baremetal_host_tools ${_dw_host}/stream_to_cpp ${_dw_stream_log}
  COMMENT "candump log -> recorded stream of monitor_cm4" VERBATIM)
driftwatch_baremetal_image(monitor_cm4 SOURCES monitor_cm4.cpp ${_dw_stream_cpp} LIBS driftwatch_monitor
  INCLUDES ${PROJECT_SOURCE_DIR}/tests/cross)
driftwatch_baremetal_image(alloc_probe SOURCES alloc_probe.cpp NO_CHECK)

if(DRIFTWATCH_OBJDUMP)
  add_custom_target(baremetal_disassembly
    COMMAND ${DRIFTWATCH_OBJDUMP} -d -C --no-show-raw-insn $<TARGET_FILE:driftwatch_baremetal>
            > ${CMAKE_CURRENT_BINARY_DIR}/driftwatch_baremetal.lst
    DEPENDS driftwatch_baremetal
    COMMENT "disassembly: ${CMAKE_CURRENT_BINARY_DIR}/driftwatch_baremetal.lst" VERBATIM)
endif()

# Tests on an emulated Cortex-M4 board (MPS2 AN386). -icount shift=0: 1 ns of virtual time per executed
# instruction, so the example's per-sample instruction counts are exact counts, not host timings.
enable_testing()
# The top-level CMakeLists enables testing only for hosted builds, so ctest in the build root (and the
# cortex-m4 test preset) would find no tests; point the root at this folder. If the top level ever enables
# testing here too, CMake's generated root file replaces this one and includes this folder anyway.
if(NOT CMAKE_CURRENT_BINARY_DIR STREQUAL CMAKE_BINARY_DIR)
  file(WRITE ${CMAKE_BINARY_DIR}/CTestTestfile.cmake "# Written by firmware/baremetal/CMakeLists.txt\nsubdirs(\"firmware/baremetal\")\n")
endif()
if(DRIFTWATCH_QEMU_SYSTEM_ARM)
  set(_dw_qemu ${DRIFTWATCH_QEMU_SYSTEM_ARM} -M mps2-an386 -cpu cortex-m4 -nographic -monitor none -serial none
      -semihosting-config enable=on,target=native -icount shift=0 -kernel)
  add_test(NAME baremetal_example_runs COMMAND ${_dw_qemu} $<TARGET_FILE:driftwatch_baremetal>)
  set_tests_properties(baremetal_example_runs PROPERTIES TIMEOUT 120 LABELS unit
    PASS_REGULAR_EXPRESSION "baremetal example: ok" FAIL_REGULAR_EXPRESSION "FAILED|fault")
  add_test(NAME baremetal_golden_digests_match_x86_64 COMMAND ${_dw_qemu} $<TARGET_FILE:golden_cm4>)
  set_tests_properties(baremetal_golden_digests_match_x86_64 PROPERTIES TIMEOUT 120 LABELS unit
    PASS_REGULAR_EXPRESSION "golden: all digests match" FAIL_REGULAR_EXPRESSION "FAILED|DIFFER|fault")
  add_test(NAME baremetal_monitor_frames_match_host COMMAND ${_dw_qemu} $<TARGET_FILE:monitor_cm4>)
  set_tests_properties(baremetal_monitor_frames_match_host PROPERTIES TIMEOUT 120 LABELS unit
    PASS_REGULAR_EXPRESSION "monitor golden: output frames match the host" FAIL_REGULAR_EXPRESSION "FAILED|DIFFER|fault")
else()
  message(STATUS "firmware/baremetal: qemu-system-arm not found; the images build but do not run")
endif()
add_test(NAME baremetal_image_check_rejects_heap
  COMMAND ${CMAKE_COMMAND} -DNM=${DRIFTWATCH_NM} -DIMAGE=$<TARGET_FILE:alloc_probe> -P ${_dw_check})
set_tests_properties(baremetal_image_check_rejects_heap PROPERTIES WILL_FAIL TRUE LABELS unit)
