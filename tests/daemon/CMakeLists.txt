# Daemon-side unit tests (firmware/, no OS, no CAN): config, state file, input files, the monitor (input gate,
# state import, telemetry, publishing grid, level shifts).
driftwatch_add_test(test_daemon_config SOURCES test_config.cpp test_state_file.cpp test_input_files.cpp LIBS driftwatch_daemon_lib)
driftwatch_add_test(test_monitor SOURCES test_monitor.cpp test_telemetry.cpp test_input_gate.cpp test_state_import.cpp
                    test_publish.cpp test_level_shift.cpp test_push_batch.cpp LIBS driftwatch_daemon_lib driftwatch_sim driftwatch_io)
# driftwatch --replay, run as a process on a driftsim-made candump log and on the golden monitor stream's log.
driftwatch_add_test(test_replay SOURCES test_replay.cpp LIBS driftwatch_hal_candump driftwatch_protocol driftwatch_health)
target_include_directories(test_replay PRIVATE ${PROJECT_SOURCE_DIR}/tests/cross)
target_compile_definitions(test_replay PRIVATE DRIFTWATCH_EXE="$<TARGET_FILE:driftwatch>" DRIFTSIM_EXE="$<TARGET_FILE:driftsim>")
add_dependencies(test_replay driftwatch driftsim)
