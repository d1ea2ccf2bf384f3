# Tests of the control core (target/): unit tests against the double reference of common/, the
# golden-scenario comparison between x86 and the Cortex-M4 image, the symbol proofs, and the
# benchmark rrr_bench_core.
add_executable(rrr_test_core
  test_ik.cpp
  test_fuzzy.cpp
  test_pi.cpp
  test_trig.cpp
  test_profile.cpp
  test_controller.cpp
)
target_link_libraries(rrr_test_core PRIVATE rrr::core rrr::golden rrr::common GTest::gtest_main)
rrr_strict(rrr_test_core)
gtest_discover_tests(rrr_test_core DISCOVERY_TIMEOUT 30)
