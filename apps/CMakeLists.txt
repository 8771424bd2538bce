find_package(CLI11 REQUIRED)
add_executable(dangerfield main.cpp sim_command.cpp cell_commands.cpp campaign_command.cpp)
target_link_libraries(dangerfield PRIVATE dangerfield::io dangerfield::sim dangerfield::cell dangerfield::peers CLI11::CLI11 nlohmann_json::nlohmann_json
  dangerfield_warnings)
if(DANGERFIELD_HAVE_VIEWER)
  add_dependencies(dangerfield dangerfield_viewer)
  install(FILES ${DANGERFIELD_VIEWER_TEMPLATE} DESTINATION ${CMAKE_INSTALL_DATADIR}/dangerfield/viewer)
endif()
install(TARGETS dangerfield RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
