# Examples that build with the project and run as tests.
add_executable(embed_loop embed_loop.cpp)
target_link_libraries(embed_loop PRIVATE dangerfield::io dangerfield_warnings)
if(DANGERFIELD_BUILD_TESTS)
  add_test(NAME example_embed_loop COMMAND embed_loop)
  set_tests_properties(example_embed_loop PROPERTIES
    PASS_REGULAR_EXPRESSION "task DONE, 0 limit violations")
endif()
