# The monitor: the per-axis pipeline (sequence policy, estimator, intervals, health rules) and the multi-axis
# monitor with its telemetry; caller-owned storage, time injected, frames in and out. No heap, no exceptions,
# no I/O; builds for every target, bare metal included.
add_library(driftwatch_monitor STATIC monitor.cpp)
target_link_libraries(driftwatch_monitor PUBLIC driftwatch_sf driftwatch_stats driftwatch_model driftwatch_protocol
                      driftwatch_health driftwatch_core_headers)
target_compile_options(driftwatch_monitor PRIVATE ${DRIFTWATCH_WARNINGS} -fno-exceptions -fno-rtti)
