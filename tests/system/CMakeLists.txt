add_executable(rrr_test_system test_world.cpp)
target_link_libraries(rrr_test_system PRIVATE rrr::system GTest::gtest_main)
rrr_strict(rrr_test_system)
gtest_discover_tests(rrr_test_system DISCOVERY_TIMEOUT 60)

# Loopback tests: the real processes, each in its own OS process, inside a private network
# namespace that the test creates (in_netns.sh). Not discovered per test: the namespace wraps
# the whole binary.
add_executable(rrr_test_loopback test_loopback.cpp)
target_link_libraries(rrr_test_loopback PRIVATE rrr::system GTest::gtest_main)
target_compile_definitions(rrr_test_loopback PRIVATE
  RRR_STAGE_BIN="$<TARGET_FILE:rrr-stage>" RRR_VISION_BIN="$<TARGET_FILE:rrr-vision>"
  RRR_CONTROLLER_BIN="$<TARGET_FILE:rrr-controller>")
add_dependencies(rrr_test_loopback rrr-stage rrr-vision rrr-controller)
rrr_strict(rrr_test_loopback)
add_test(NAME loopback.lockstep_across_processes_equals_one_process
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/in_netns.sh $<TARGET_FILE:rrr_test_loopback>
                 --gtest_filter=Loopback.LockstepAcrossProcessesEqualsOneProcess)
add_test(NAME loopback.real_clock_move_and_latency
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/in_netns.sh $<TARGET_FILE:rrr_test_loopback>
                 --gtest_filter=Loopback.RealClockMoveAndMeasurementLatency)
set_tests_properties(loopback.lockstep_across_processes_equals_one_process
                     loopback.real_clock_move_and_latency PROPERTIES TIMEOUT 120 RUN_SERIAL TRUE)
