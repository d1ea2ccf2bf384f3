add_executable(rrr_test_common
  test_kinematics.cpp
  test_stage_model.cpp
  test_model_file_faults.cpp
  test_workspace.cpp
)
target_link_libraries(rrr_test_common PRIVATE rrr::common rrr::gtest_main)
rrr_strict(rrr_test_common)
gtest_discover_tests(rrr_test_common DISCOVERY_TIMEOUT 30)

add_executable(rrr_bench_kinematics bench_kinematics.cpp)
target_link_libraries(rrr_bench_kinematics PRIVATE rrr::common benchmark::benchmark)
rrr_strict(rrr_bench_kinematics)
