# driftlab explain: fit, Monte Carlo band, misfit, cause, extension, gain. Host only.
find_package(Threads REQUIRED)
add_library(driftwatch_explain STATIC record_sf.cpp expected_sf.cpp sf_fit.cpp band.cpp loop_view.cpp periodogram.cpp window_means.cpp step_locator.cpp effect_size.cpp explain.cpp report.cpp)
target_include_directories(driftwatch_explain PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(driftwatch_explain PUBLIC driftwatch_io driftwatch_sim driftwatch_model driftwatch_sf driftwatch_fit driftwatch_loop
                      Threads::Threads)
target_compile_options(driftwatch_explain PRIVATE ${DRIFTWATCH_WARNINGS})
