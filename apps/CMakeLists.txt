add_executable(dangerfield main.cpp)
target_link_libraries(dangerfield PRIVATE dangerfield::io CLI11::CLI11 nlohmann_json::nlohmann_json
  dangerfield_warnings)
