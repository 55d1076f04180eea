include(GoogleTest)

function(ossicle_test name)
  add_executable(${name} ${name}.cpp ${ARGN})
  target_link_libraries(${name} PRIVATE ossicle_generator GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE OSSICLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             OSSICLE_BINARY_DIR="${PROJECT_BINARY_DIR}")
  ossicle_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

ossicle_test(test_model_file)
