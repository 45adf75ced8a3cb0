# Host-side sensor frame sequencing with seeded fault injection, and the candump log format.
add_library(driftwatch_feed STATIC feeder.cpp fault_spec.cpp candump.cpp)
target_include_directories(driftwatch_feed PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(driftwatch_feed PUBLIC driftwatch_protocol)
target_compile_options(driftwatch_feed PRIVATE ${DRIFTWATCH_WARNINGS})
