# core/monitor on its own (no firmware/, no OS): caller storage, the function-pointer sink, configuration limits.
driftwatch_add_test(test_core_monitor SOURCES test_core_monitor.cpp LIBS driftwatch_monitor)
