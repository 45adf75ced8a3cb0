# hal/: what can be checked without a CAN kernel or a GPIO chip (reopen backoff, open errors, the health line
# driver against an in-memory line).
driftwatch_add_test(test_hal SOURCES test_hal.cpp test_health_line.cpp LIBS driftwatch_hal_can driftwatch_hal_gpio)
