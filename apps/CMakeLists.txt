add_executable(dangerfield main.cpp sim_command.cpp cell_commands.cpp)
target_link_libraries(dangerfield PRIVATE dangerfield::io dangerfield::sim dangerfield::cell dangerfield::peers CLI11::CLI11 nlohmann_json::nlohmann_json
  dangerfield_warnings)
target_compile_definitions(dangerfield PRIVATE DANGERFIELD_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts"
  DANGERFIELD_SCENARIOS_DIR="${PROJECT_SOURCE_DIR}/scenarios"
  DANGERFIELD_VIEWER_TEMPLATE="${DANGERFIELD_VIEWER_TEMPLATE}")
if(DANGERFIELD_HAVE_VIEWER)
  add_dependencies(dangerfield dangerfield_viewer)
endif()
