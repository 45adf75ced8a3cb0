driftwatch_add_test(test_sf_estimator SOURCES test_estimator.cpp LIBS driftwatch_sf)
driftwatch_add_test(test_sf_block_path SOURCES test_block_path.cpp LIBS driftwatch_sf)
driftwatch_add_test(test_wide_int SOURCES test_wide_int.cpp LIBS driftwatch_fixed LABELS unit core)
# Its own binary: it replaces the global allocator.
driftwatch_add_test(test_sf_no_alloc SOURCES test_no_alloc.cpp LIBS driftwatch_sf)
