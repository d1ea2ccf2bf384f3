# The controller's x86 shell (host/controller): rrr::controller::ControllerNode in one process
# over memq://, fed and read back with lcm-gen's types. Fast: no processes, no network.
add_executable(rrr_test_controller_node test_controller_node.cpp)
target_link_libraries(rrr_test_controller_node PRIVATE rrr::controller_node rrr::convert rrr::common
                      rrr::gtest_main)
rrr_strict(rrr_test_controller_node)
gtest_discover_tests(rrr_test_controller_node DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 60)
