# Published reference results (Stable32, NIST SP 1065 / NBS14, the avar peer curve), through the library
# API and through the driftlab binary. Data-dependent cases skip with a warning when DRIFTWATCH_DATA is absent.
find_package(nlohmann_json 3 REQUIRED)
driftwatch_add_test(test_reference_stable32 SOURCES test_stable32.cpp LIBS driftwatch_io LABELS reference)
driftwatch_add_test(test_reference_adis_av SOURCES test_adis_av.cpp LIBS driftwatch_io LABELS reference)
driftwatch_add_test(test_reference_driftlab SOURCES test_driftlab_e2e.cpp LIBS nlohmann_json::nlohmann_json LABELS reference)
target_compile_definitions(test_reference_driftlab PRIVATE DRIFTLAB_EXE="$<TARGET_FILE:driftlab>")
add_dependencies(test_reference_driftlab driftlab)
# driftlab fit on every ADIS16405 axis (~50 s a fit on the host): its own target, slow under emulation.
driftwatch_add_test(test_reference_adis_fit SOURCES test_adis_fit.cpp LIBS nlohmann_json::nlohmann_json LABELS reference)
target_compile_definitions(test_reference_adis_fit PRIVATE DRIFTLAB_EXE="$<TARGET_FILE:driftlab>")
add_dependencies(test_reference_adis_fit driftlab)
# driftlab characterise on ADIS16405 imu1 x against the classic reading (one 10^6-sample fit, ~50 s).
driftwatch_add_test(test_reference_adis_characterise SOURCES test_adis_characterise.cpp LIBS nlohmann_json::nlohmann_json LABELS reference)
target_compile_definitions(test_reference_adis_characterise PRIVATE DRIFTLAB_EXE="$<TARGET_FILE:driftlab>")
add_dependencies(test_reference_adis_characterise driftlab)
