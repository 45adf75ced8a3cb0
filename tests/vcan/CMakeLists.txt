# vcan integration tests: run inside User-Mode Linux (scripts/uml/run-in-uml.sh), label `vcan`.
# Each test is one UML boot that runs several checks (boots are slow); without /usr/bin/linux.uml they FAIL
# with a message, unless DRIFTWATCH_SKIP_VCAN=1 (then they are reported as skipped, return code 77).
add_executable(health_listen health_listen.cpp)
target_link_libraries(health_listen PRIVATE driftwatch_hal_can driftwatch_protocol)
target_compile_options(health_listen PRIVATE ${DRIFTWATCH_WARNINGS})

set(_dw_vcan_env
  "DRIFTWATCH_BIN=${PROJECT_BINARY_DIR}"
  "DRIFTWATCH_SRC=${PROJECT_SOURCE_DIR}")
foreach(t faults interface load telemetry replay)
  add_test(NAME vcan_${t}
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/uml/run-in-uml.sh --timeout 400 --
                   bash ${CMAKE_CURRENT_SOURCE_DIR}/vcan_${t}.sh)
  # RUN_SERIAL: the checks have wall-clock parts (silence timeout); a loaded machine would make them flaky.
  set_tests_properties(vcan_${t} PROPERTIES LABELS vcan SKIP_RETURN_CODE 77 TIMEOUT 450 RUN_SERIAL TRUE
                       ENVIRONMENT "${_dw_vcan_env}"
                       REQUIRED_FILES "${PROJECT_BINARY_DIR}/firmware/driftwatch")
endforeach()
