# Message text helpers (header only).
add_library(driftwatch_text INTERFACE)
target_include_directories(driftwatch_text INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/..)
