add_executable(rrr_test_system test_world.cpp)
target_link_libraries(rrr_test_system PRIVATE rrr::system GTest::gtest_main)
rrr_strict(rrr_test_system)
gtest_discover_tests(rrr_test_system DISCOVERY_TIMEOUT 60)
