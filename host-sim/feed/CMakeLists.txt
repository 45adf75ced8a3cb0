# Host-side sensor frame sequencing with seeded fault injection (the candump log format is hal/candump).
add_library(driftwatch_feed STATIC feeder.cpp fault_spec.cpp)
target_include_directories(driftwatch_feed PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(driftwatch_feed PUBLIC driftwatch_protocol driftwatch_hal_candump)
target_compile_options(driftwatch_feed PRIVATE ${DRIFTWATCH_WARNINGS})
