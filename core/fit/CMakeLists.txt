# Weighted Levenberg-Marquardt fit of model components to multi-order SF estimates. Fixed-size Eigen
# (no heap), hosted only (HOSTED_ONLY: Eigen stays out of the bare-metal build).
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
add_library(driftwatch_fit STATIC fit.cpp poly_means.cpp special.cpp verdict.cpp)
target_link_libraries(driftwatch_fit PUBLIC driftwatch_model driftwatch_stats driftwatch_core_headers Eigen3::Eigen)
target_compile_options(driftwatch_fit PRIVATE ${DRIFTWATCH_WARNINGS} -fno-exceptions -fno-rtti)
