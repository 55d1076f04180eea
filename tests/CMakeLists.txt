include(GoogleTest)

# Kernels used only by tests: generated into the build tree at build time.
set(OSSICLE_TEST_KERNELS ${PROJECT_BINARY_DIR}/test_kernels)
foreach(links 2 3)
  add_generated_model(chain_${links} CHAIN ${links} OUTPUT_DIR ${OSSICLE_TEST_KERNELS})
endforeach()

function(ossicle_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ossicle_generator GTest::gtest_main ${ARGN})
  target_compile_definitions(${name} PRIVATE OSSICLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                             OSSICLE_BINARY_DIR="${PROJECT_BINARY_DIR}"
                                             OSSICLE_GENERATE="$<TARGET_FILE:ossicle-generate>")
  ossicle_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

ossicle_test(test_model_file)
ossicle_test(test_program)
ossicle_test(test_closed_forms)
ossicle_test(test_kane_lagrange)
ossicle_test(test_christoffel)
ossicle_test(test_kinematics)
ossicle_test(test_constraints)
ossicle_test(test_units)
