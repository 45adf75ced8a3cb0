# Daemon-side unit tests (firmware/, no OS, no CAN): config, state file, the monitor and its telemetry.
driftwatch_add_test(test_daemon_config SOURCES test_config.cpp test_state_file.cpp LIBS driftwatch_daemon_lib)
driftwatch_add_test(test_monitor SOURCES test_monitor.cpp test_telemetry.cpp LIBS driftwatch_daemon_lib driftwatch_sim)
