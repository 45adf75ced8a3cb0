# Cross-target identity of the estimator (see test_golden_digest.cpp). Runs on every Linux target; the
# Cortex-M4 image in firmware/baremetal runs the same workload (golden_scenario.hpp).
driftwatch_add_test(test_cross_golden SOURCES test_golden_digest.cpp LIBS driftwatch_sf)

# The same test with the estimator recompiled on the portable two-word 128-bit path, so that x86-64 and
# aarch64 prove it too (armhf has no other path). Registered by hand for its own test-name prefix.
add_executable(test_cross_golden_portable test_golden_digest.cpp ${PROJECT_SOURCE_DIR}/core/sf/estimator.cpp)
target_link_libraries(test_cross_golden_portable PRIVATE driftwatch_test_main driftwatch_core_headers driftwatch_fixed)
target_compile_definitions(test_cross_golden_portable PRIVATE DRIFTWATCH_FORCE_PORTABLE_INT128=1)
target_compile_options(test_cross_golden_portable PRIVATE ${DRIFTWATCH_WARNINGS})
catch_discover_tests(test_cross_golden_portable TEST_PREFIX "portable128: "
  PROPERTIES LABELS unit ENVIRONMENT "DRIFTWATCH_DATA=${DRIFTWATCH_DATA}")

# The same identity on the reference records, through the host reader and driver (host-sim/io): counts,
# exact sums and readouts against digests computed on x86-64 (test_reference_digest.cpp).
driftwatch_add_test(test_cross_reference SOURCES test_reference_digest.cpp LIBS driftwatch_io LABELS reference)

# The whole core monitor on a fixed frame stream: its output frames against the digest recorded on x86-64
# (the Cortex-M4 image firmware/baremetal/monitor_cm4.cpp checks the same digest).
driftwatch_add_test(test_cross_golden_monitor SOURCES test_golden_monitor.cpp LIBS driftwatch_monitor)

# The same stream as a candump -L log: write_monitor_stream_log OUT (the log the Cortex-M4 image links in and
# tests/daemon/test_replay.cpp replays through the daemon).
add_executable(write_monitor_stream_log write_monitor_stream_log.cpp)
target_link_libraries(write_monitor_stream_log PRIVATE driftwatch_hal_candump driftwatch_protocol driftwatch_core_headers)
target_compile_options(write_monitor_stream_log PRIVATE ${DRIFTWATCH_WARNINGS})
