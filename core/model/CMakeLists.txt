# The drift model: D^N(tau) and the rate PSD of every component (closed forms), polynomial-order
# identification. Double precision, no heap, no exceptions, no Eigen (builds for bare metal too).
add_library(driftwatch_model STATIC structure_function.cpp poly_order.cpp)
target_link_libraries(driftwatch_model PUBLIC driftwatch_stats driftwatch_core_headers)
target_compile_options(driftwatch_model PRIVATE ${DRIFTWATCH_WARNINGS} -fno-exceptions -fno-rtti)
