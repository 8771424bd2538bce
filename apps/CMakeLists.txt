add_executable(dangerfield main.cpp sim_command.cpp)
target_link_libraries(dangerfield PRIVATE dangerfield::io dangerfield::sim CLI11::CLI11 nlohmann_json::nlohmann_json
  dangerfield_warnings)
target_compile_definitions(dangerfield PRIVATE DANGERFIELD_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts"
  DANGERFIELD_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios")
