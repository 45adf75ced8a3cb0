find_package(Eigen3 3.3 REQUIRED NO_MODULE)
driftwatch_add_test(fit_tests SOURCES test_fit_exact.cpp test_fit_errors.cpp test_fit_options.cpp test_fit_poly_means.cpp
                    test_fit_verdict.cpp test_fit_covariance.cpp
                    LIBS driftwatch_fit)
# The allocation test compiles the fit's sources itself with EIGEN_RUNTIME_NO_MALLOC, so that any heap use
# inside Eigen in the fit aborts the test.
# The sources are those of driftwatch_fit (its SOURCES property), so that a new file of the fit is covered too.
get_target_property(_fit_sources driftwatch_fit SOURCES)
get_target_property(_fit_dir driftwatch_fit SOURCE_DIR)
list(TRANSFORM _fit_sources PREPEND ${_fit_dir}/)
driftwatch_add_test(fit_nomalloc_tests SOURCES test_fit_nomalloc.cpp ${_fit_sources}
                    LIBS driftwatch_model driftwatch_stats Eigen3::Eigen)
target_compile_definitions(fit_nomalloc_tests PRIVATE EIGEN_RUNTIME_NO_MALLOC)
# Eigen checks "malloc allowed" with eigen_assert, which NDEBUG (Release) compiles out: without -UNDEBUG the
# test could not fail in the default configuration.
target_compile_options(fit_nomalloc_tests PRIVATE -UNDEBUG)
driftwatch_add_test(fit_recovery_tests SOURCES test_fit_recovery.cpp LIBS driftwatch_fit driftwatch_sf driftwatch_sim)
driftwatch_add_test(fit_cli_tests SOURCES test_fit_cli.cpp LIBS driftwatch_modelio driftwatch_sim)
add_dependencies(fit_cli_tests driftlab)
