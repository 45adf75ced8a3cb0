# explain: the hidden-effect suite and the pipeline's unit tests. Label: explain.
driftwatch_add_test(explain_hidden_tests SOURCES test_explain_hidden.cpp LIBS driftwatch_explain LABELS explain)
driftwatch_add_test(explain_unit_tests SOURCES test_explain_unit.cpp LIBS driftwatch_explain LABELS explain)
