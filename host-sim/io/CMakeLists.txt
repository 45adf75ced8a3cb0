# Recording reader and batch structure functions for the host tools (driftlab, driftsim). Host only:
# std::vector/std::string/exceptions at this edge; the core it feeds stays allocation-free.
find_package(ZLIB REQUIRED)
add_library(driftwatch_io STATIC decimal.cpp byte_source.cpp recording.cpp sf_batch.cpp input_options.cpp units.cpp)
target_include_directories(driftwatch_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(driftwatch_io PUBLIC driftwatch_sf PRIVATE ZLIB::ZLIB)
target_compile_options(driftwatch_io PRIVATE ${DRIFTWATCH_WARNINGS})
# EDF, confidence intervals and noise identification when core/stats is built (else they are null).
if(TARGET driftwatch_stats)
  target_link_libraries(driftwatch_io PUBLIC driftwatch_stats)
  target_compile_definitions(driftwatch_io PRIVATE DRIFTWATCH_IO_WITH_STATS=1)
endif()
