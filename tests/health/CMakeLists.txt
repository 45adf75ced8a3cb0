# core/health: hysteresis, rules, axis and bus monitors (no OS, no CAN; time injected).
driftwatch_add_test(test_health SOURCES test_health.cpp LIBS driftwatch_health)
