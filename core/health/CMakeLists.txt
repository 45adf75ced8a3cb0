# Health rules: fixed-size, no heap, no I/O, time injected. Header-only logic behind an INTERFACE target.
add_library(driftwatch_health INTERFACE)
target_link_libraries(driftwatch_health INTERFACE driftwatch_core_headers driftwatch_stats)
