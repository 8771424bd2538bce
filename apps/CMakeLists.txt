add_executable(dangerfield main.cpp)
target_link_libraries(dangerfield PRIVATE dangerfield::io CLI11::CLI11 nlohmann_json::nlohmann_json
  dangerfield_warnings)
target_compile_definitions(dangerfield PRIVATE DANGERFIELD_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
