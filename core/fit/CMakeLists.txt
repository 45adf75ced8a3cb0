# Weighted Levenberg-Marquardt fit of model components to multi-order SF estimates. Fixed-size Eigen
# (no heap), hosted only (HOSTED_ONLY: Eigen stays out of the bare-metal build).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
# One concept a file: fit.cpp the driver, problem.cpp the model and chi2, levenberg_marquardt.cpp, grid_start.cpp
# the start search, sandwich.cpp the covariance, poly_means.cpp the polynomial from the means, sets.cpp the
# named component sets, verdict.cpp the status. tests/fit's allocation test compiles these SOURCES itself.
add_library(driftwatch_fit STATIC fit.cpp grid_start.cpp levenberg_marquardt.cpp poly_means.cpp problem.cpp sandwich.cpp
            sets.cpp special.cpp verdict.cpp)
target_link_libraries(driftwatch_fit PUBLIC driftwatch_model driftwatch_stats driftwatch_core_headers Eigen3::Eigen)
target_compile_options(driftwatch_fit PRIVATE ${DRIFTWATCH_WARNINGS} -fno-exceptions -fno-rtti)
