# Statistics: chi-square quantiles, Greenhall EDF, confidence intervals, noise identification.
find_package(ZLIB REQUIRED)
driftwatch_add_test(stats_tests
  SOURCES test_chi2.cpp test_edf.cpp test_edf_montecarlo.cpp test_estimator_edf.cpp test_interval.cpp
          test_noise_id.cpp test_stable32_ci.cpp
  LIBS driftwatch_stats driftwatch_sf ZLIB::ZLIB
  LABELS stats)
