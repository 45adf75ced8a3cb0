# explain: the hidden-effect suite and the pipeline's unit tests. Label: explain.
driftwatch_add_test(explain_hidden_tests SOURCES test_explain_hidden.cpp LIBS driftwatch_explain LABELS explain)
driftwatch_add_test(explain_unit_tests SOURCES test_explain_unit.cpp LIBS driftwatch_explain LABELS explain)
driftwatch_add_test(test_inject_measured SOURCES test_inject_measured.cpp LIBS driftwatch_io driftwatch_sim LABELS explain)
target_compile_definitions(test_inject_measured PRIVATE DRIFTSIM_EXE="$<TARGET_FILE:driftsim>" DRIFTLAB_EXE="$<TARGET_FILE:driftlab>")
add_dependencies(test_inject_measured driftsim driftlab)
