# Synthesis tests (host-sim/sim): structure functions of generated data against the model, determinism,
# golden pins, sensor effects, the driftsim generate CLI.
driftwatch_add_test(test_sim_sf_match SOURCES test_sf_match.cpp
                    LIBS driftwatch_sim driftwatch_sf driftwatch_model driftwatch_stats)
driftwatch_add_test(test_sim_rng SOURCES test_rng.cpp LIBS driftwatch_sim)
target_compile_options(test_sim_rng PRIVATE -ffp-contract=off)
driftwatch_add_test(test_sim_synth SOURCES test_synth.cpp LIBS driftwatch_sim)
driftwatch_add_test(test_sim_generate_cli SOURCES test_generate_cli.cpp LIBS driftwatch_sim)
target_compile_definitions(test_sim_generate_cli PRIVATE DRIFTSIM_EXE="$<TARGET_FILE:driftsim>"
                           DRIFTLAB_EXE="$<TARGET_FILE:driftlab>")
add_dependencies(test_sim_generate_cli driftsim driftlab)
