# Integration tests of the `rrr` command line: the real binary, run as a user would.
add_executable(rrr_test_cli test_cli_kinematics.cpp cli_runner.cpp)
target_link_libraries(rrr_test_cli PRIVATE GTest::gtest_main)
target_compile_definitions(rrr_test_cli PRIVATE RRR_BIN="$<TARGET_FILE:rrr>"
                                                RRR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(rrr_test_cli rrr)
rrr_strict(rrr_test_cli)
gtest_discover_tests(rrr_test_cli DISCOVERY_TIMEOUT 30)
