# driftlab sf at its edge: the recording reader's rules (decimal parsing, the LSB rule, cells) as unit tests,
# and the built binary's error messages and exit codes.
driftwatch_add_test(test_io_reader SOURCES test_reader.cpp LIBS driftwatch_io LABELS cli)
# The one option parser (common/cli), every error form.
driftwatch_add_test(test_cli_argv SOURCES test_argv.cpp LIBS driftwatch_cli LABELS cli)
driftwatch_add_test(test_input_options SOURCES test_input_options.cpp LIBS driftwatch_io LABELS cli)
driftwatch_add_test(test_cli_errors SOURCES test_cli_errors.cpp LABELS cli)
target_compile_definitions(test_cli_errors PRIVATE DRIFTLAB_EXE="$<TARGET_FILE:driftlab>")
add_dependencies(test_cli_errors driftlab)
driftwatch_add_test(test_units SOURCES test_units.cpp LIBS driftwatch_io LABELS cli)
target_compile_definitions(test_units PRIVATE DRIFTLAB_EXE="$<TARGET_FILE:driftlab>")
add_dependencies(test_units driftlab)
driftwatch_add_test(test_sf_stream SOURCES test_sf_stream.cpp LIBS driftwatch_io LABELS cli)
target_compile_definitions(test_sf_stream PRIVATE DRIFTLAB_EXE="$<TARGET_FILE:driftlab>")
add_dependencies(test_sf_stream driftlab)
# The exit-code table (docs/exit-codes.md) on every tool and subcommand.
driftwatch_add_test(test_cli_exit_codes SOURCES test_exit_codes.cpp LABELS cli)
target_compile_definitions(test_cli_exit_codes PRIVATE DRIFTLAB_EXE="$<TARGET_FILE:driftlab>"
                           DRIFTSIM_EXE="$<TARGET_FILE:driftsim>" DRIFTWATCH_EXE="$<TARGET_FILE:driftwatch>"
                           EXPECTED_VERSION="${PROJECT_VERSION}")
add_dependencies(test_cli_exit_codes driftlab driftsim driftwatch)
find_package(nlohmann_json 3 REQUIRED)
# driftlab characterise end to end: a simulated sensor (driftsim) recovered, imu.yaml parsed by python3-yaml,
# bad input refused with nothing written (two fits of 10^5 samples: ~10-90 s of CPU, the fit's cost varies).
driftwatch_add_test(test_cli_characterise SOURCES test_characterise.cpp LIBS nlohmann_json::nlohmann_json LABELS cli)
target_compile_definitions(test_cli_characterise PRIVATE DRIFTLAB_EXE="$<TARGET_FILE:driftlab>" DRIFTSIM_EXE="$<TARGET_FILE:driftsim>")
add_dependencies(test_cli_characterise driftlab driftsim)
# The shared input options on every command that reads a recording (explain's --kind and --binary, replay).
driftwatch_add_test(test_cli_shared_inputs SOURCES test_shared_inputs.cpp LABELS cli)
target_compile_definitions(test_cli_shared_inputs PRIVATE DRIFTLAB_EXE="$<TARGET_FILE:driftlab>" DRIFTSIM_EXE="$<TARGET_FILE:driftsim>")
add_dependencies(test_cli_shared_inputs driftlab driftsim)
# Progress on stderr (io/progress.hpp) and explain's --quiet.
driftwatch_add_test(test_progress SOURCES test_progress.cpp LIBS driftwatch_io LABELS cli)
target_compile_definitions(test_progress PRIVATE DRIFTLAB_EXE="$<TARGET_FILE:driftlab>")
add_dependencies(test_progress driftlab)
driftwatch_add_test(test_time_axis SOURCES test_time_axis.cpp LIBS driftwatch_io LABELS cli)
target_compile_definitions(test_time_axis PRIVATE DRIFTLAB_EXE="$<TARGET_FILE:driftlab>")
add_dependencies(test_time_axis driftlab)
