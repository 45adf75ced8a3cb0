# firmware/: the `driftwatch` daemon (Linux controller). Its logic is a library so tests and fuzzers link it.
# (firmware/baremetal/ belongs to the toolchains area and is added from the top level for bare-metal builds.)
# CLI11 reads the INI configuration (config.cpp); the command line is common/cli's (main.cpp).
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)

add_library(driftwatch_daemon_lib STATIC config.cpp state_file.cpp monitor.cpp reference_model.cpp regular_file.cpp replay.cpp)
target_include_directories(driftwatch_daemon_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(driftwatch_daemon_lib PUBLIC driftwatch_health driftwatch_sf driftwatch_model driftwatch_stats
                      driftwatch_protocol driftwatch_hal_gpio driftwatch_hal_candump CLI11::CLI11 PRIVATE driftwatch_modelio)
target_compile_options(driftwatch_daemon_lib PRIVATE ${DRIFTWATCH_WARNINGS})

add_executable(driftwatch main.cpp)
target_link_libraries(driftwatch PRIVATE driftwatch_cli driftwatch_daemon_lib driftwatch_hal_can driftwatch_hal_gpio driftwatch_version)
target_compile_options(driftwatch PRIVATE ${DRIFTWATCH_WARNINGS})

# libFuzzer targets live in fuzz/ (clang, -DDRIFTWATCH_FUZZ=ON); the top level does not add that folder.
if(DRIFTWATCH_FUZZ)
  enable_testing()  # the top level enables testing only after this folder; ctest must see the fuzz tests
  add_subdirectory(${PROJECT_SOURCE_DIR}/fuzz ${PROJECT_BINARY_DIR}/fuzz)
endif()
