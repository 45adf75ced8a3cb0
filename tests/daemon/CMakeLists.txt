# Daemon-side unit tests (no OS, no CAN): health rules with fakes, the GPIO line driver, config, state file.
driftwatch_add_test(test_health SOURCES test_health.cpp LIBS driftwatch_health driftwatch_hal_gpio)
driftwatch_add_test(test_hal SOURCES test_hal.cpp LIBS driftwatch_hal_can)
if(TARGET driftwatch_daemon_lib)
  driftwatch_add_test(test_daemon_config SOURCES test_config.cpp test_state_file.cpp test_input_files.cpp LIBS driftwatch_daemon_lib)
  if(TARGET driftwatch_sim)
    driftwatch_add_test(test_monitor SOURCES test_monitor.cpp test_telemetry.cpp test_input_gate.cpp test_state_import.cpp
                        LIBS driftwatch_daemon_lib driftwatch_sim driftwatch_io)
  endif()
endif()
