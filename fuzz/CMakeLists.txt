# libFuzzer targets (clang only, -DDRIFTWATCH_FUZZ=ON): every CAN frame decoder, the replay's candump reader, the
# daemon's monitor, its config parser (and the model JSON reader), the state-file decoder, the estimator's state
# validator (sf::Estimator::check_state), the host tools' recording reader (with its line cap). The code under test is compiled into each target with
# -fsanitize=fuzzer,address,undefined. ctest label `fuzz`: each target runs for DRIFTWATCH_FUZZ_SECONDS
# (default 20) from its seed corpus; any crash, leak or sanitizer report fails the test.
# Added from firmware/CMakeLists.txt (the top level does not list fuzz/).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "DRIFTWATCH_FUZZ=ON needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
endif()
# The top level calls enable_testing() after firmware/ (which adds this folder): enable it here too.
enable_testing()
set(DRIFTWATCH_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs under ctest")
set(_fz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g -O1)

file(GLOB _fz_protocol_src ${PROJECT_SOURCE_DIR}/core/protocol/*.cpp)
set(_fz_fw ${PROJECT_SOURCE_DIR}/firmware)

function(driftwatch_fuzz name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS;INCLUDES" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_compile_options(${name} PRIVATE ${_fz_flags})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/core ${F_INCLUDES})
  target_compile_definitions(${name} PRIVATE DRIFTWATCH_SF_MAX_ORDER=${DRIFTWATCH_SF_MAX_ORDER})
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  set(_corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
  add_test(NAME ${name}
           COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1
                   sh -c "mkdir -p '${_corpus}' && cp -n ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name}/* '${_corpus}/' 2>/dev/null; exec '$<TARGET_FILE:${name}>' -max_total_time=${DRIFTWATCH_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 '${_corpus}'")
  set_tests_properties(${name} PROPERTIES LABELS fuzz TIMEOUT 300)
endfunction()

driftwatch_fuzz(fuzz_frames SOURCES fuzz_frames.cpp ${_fz_protocol_src})
# The candump reader of the offline replay: in place and line by line agree on every input.
driftwatch_fuzz(fuzz_candump SOURCES fuzz_candump.cpp ${PROJECT_SOURCE_DIR}/hal/candump.cpp INCLUDES ${PROJECT_SOURCE_DIR}/hal)
driftwatch_fuzz(fuzz_state SOURCES fuzz_state.cpp ${_fz_fw}/state_file.cpp ${_fz_fw}/regular_file.cpp INCLUDES ${_fz_fw})
driftwatch_fuzz(fuzz_state_validator SOURCES fuzz_state_validator.cpp ${PROJECT_SOURCE_DIR}/core/sf/estimator.cpp)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
driftwatch_fuzz(fuzz_config SOURCES fuzz_config.cpp ${_fz_fw}/config.cpp ${_fz_fw}/reference_model.cpp ${_fz_fw}/regular_file.cpp
                ${PROJECT_SOURCE_DIR}/core/model/structure_function.cpp ${PROJECT_SOURCE_DIR}/common/modelio/model_file.cpp
                INCLUDES ${_fz_fw} ${PROJECT_SOURCE_DIR}/hal ${PROJECT_SOURCE_DIR}/host-sim ${PROJECT_SOURCE_DIR}/common
                LIBS CLI11::CLI11 nlohmann_json::nlohmann_json)
# The monitor itself, with the core it runs on compiled in (fuzz flags on all of it).
file(GLOB _fz_core_src ${PROJECT_SOURCE_DIR}/core/sf/*.cpp ${PROJECT_SOURCE_DIR}/core/model/*.cpp ${PROJECT_SOURCE_DIR}/core/stats/*.cpp
     ${PROJECT_SOURCE_DIR}/core/monitor/*.cpp)
driftwatch_fuzz(fuzz_monitor SOURCES fuzz_monitor.cpp ${_fz_fw}/monitor.cpp ${_fz_fw}/state_file.cpp ${_fz_fw}/regular_file.cpp ${_fz_protocol_src} ${_fz_core_src}
                INCLUDES ${_fz_fw} ${PROJECT_SOURCE_DIR}/hal)
# The recording reader of driftlab/driftsim (host-sim/io): text and gzip input, the line cap.
find_package(ZLIB REQUIRED)
driftwatch_fuzz(fuzz_reader SOURCES fuzz_reader.cpp ${PROJECT_SOURCE_DIR}/host-sim/io/byte_source.cpp
                ${PROJECT_SOURCE_DIR}/host-sim/io/decimal.cpp ${PROJECT_SOURCE_DIR}/host-sim/io/recording.cpp
                ${PROJECT_SOURCE_DIR}/host-sim/io/rate_bias.cpp
                INCLUDES ${PROJECT_SOURCE_DIR}/host-sim ${PROJECT_SOURCE_DIR}/common LIBS ZLIB::ZLIB)
