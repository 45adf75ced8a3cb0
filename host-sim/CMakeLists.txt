# Host tools: driftsim (synthesis, CAN feeder) and driftlab (offline analysis). Libraries first.
# Every library subfolder with a CMakeLists.txt (io, sim, explain, ...); tools are below.
foreach(d io sim feed explain)
  add_subdirectory(${d})
endforeach()

# driftlab: one file per subcommand (cmd_*.cpp), registered through driftlab/command.hpp.
file(GLOB _driftlab_cmds ${CMAKE_CURRENT_SOURCE_DIR}/driftlab/cmd_*.cpp)
add_executable(driftlab driftlab/main.cpp driftlab/fit_run.cpp driftlab/characterise.cpp driftlab/characterise_output.cpp driftlab/time_axis_json.cpp
               ${_driftlab_cmds})
target_compile_options(driftlab PRIVATE ${DRIFTWATCH_WARNINGS})
target_include_directories(driftlab PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# driftsim: same pattern.
file(GLOB _driftsim_cmds ${CMAKE_CURRENT_SOURCE_DIR}/driftsim/cmd_*.cpp)
add_executable(driftsim driftsim/main.cpp ${_driftsim_cmds})
target_compile_options(driftsim PRIVATE ${DRIFTWATCH_WARNINGS})
target_include_directories(driftsim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(driftlab PRIVATE driftwatch_version)
target_link_libraries(driftsim PRIVATE driftwatch_version)

foreach(lib driftwatch_sf driftwatch_stats driftwatch_model driftwatch_io driftwatch_sim driftwatch_modelio driftwatch_feed driftwatch_protocol driftwatch_fit driftwatch_psd driftwatch_loop
            driftwatch_hal_can driftwatch_explain)
  target_link_libraries(driftlab PRIVATE ${lib})
  target_link_libraries(driftsim PRIVATE ${lib})
endforeach()
