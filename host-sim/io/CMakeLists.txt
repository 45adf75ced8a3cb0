# Recording reader and batch structure functions for the host tools (driftlab, driftsim). Host only:
# std::vector/std::string/exceptions at this edge; the core it feeds stays allocation-free.
find_package(ZLIB REQUIRED)
add_library(driftwatch_io STATIC decimal.cpp byte_source.cpp recording.cpp sf_batch.cpp rate_bias.cpp sf_stream.cpp time_axis.cpp input_options.cpp
            output_file.cpp units.cpp progress.cpp gnuplot.cpp)
target_include_directories(driftwatch_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(driftwatch_io PUBLIC driftwatch_cli driftwatch_sf driftwatch_stats PRIVATE ZLIB::ZLIB)
target_compile_options(driftwatch_io PRIVATE ${DRIFTWATCH_WARNINGS})
