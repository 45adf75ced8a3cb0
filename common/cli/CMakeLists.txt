# The one command-line parser of driftlab, driftsim and driftwatch (argv.hpp) and its value parsers.
add_library(driftwatch_cli STATIC argv.cpp value.cpp)
target_include_directories(driftwatch_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_compile_options(driftwatch_cli PRIVATE ${DRIFTWATCH_WARNINGS})
