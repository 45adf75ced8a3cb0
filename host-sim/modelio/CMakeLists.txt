# Model files (JSON, nlohmann-json): read and write the drift model with optional stderr and fit quality.
find_package(nlohmann_json 3 REQUIRED)
add_library(driftwatch_modelio STATIC model_file.cpp)
target_include_directories(driftwatch_modelio PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(driftwatch_modelio PUBLIC driftwatch_model driftwatch_core_headers nlohmann_json::nlohmann_json
                      PRIVATE driftwatch_cli)
target_compile_options(driftwatch_modelio PRIVATE ${DRIFTWATCH_WARNINGS})
