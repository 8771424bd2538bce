# libFuzzer targets (clang only; `make fuzz`): the four device parsers, the
# scenario and cell readers, and eval's JSON.
foreach(target egm rdt rtde skeleton config eval)
  add_executable(fuzz_${target} fuzz_${target}.cpp)
  target_link_libraries(fuzz_${target} PRIVATE dangerfield::drivers)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(fuzz_config PRIVATE dangerfield_cell dangerfield_sim)
target_compile_definitions(fuzz_config PRIVATE DANGERFIELD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
