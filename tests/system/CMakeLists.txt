add_executable(rrr_test_system test_world.cpp)
target_link_libraries(rrr_test_system PRIVATE rrr::system rrr::gtest_main)
rrr_strict(rrr_test_system)
gtest_discover_tests(rrr_test_system DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)

# Loopback tests: the real processes, each in its own OS process, inside a private network
# namespace that the test creates (in_netns.sh). Not discovered per test: the namespace wraps
# the whole binary.
add_executable(rrr_test_loopback test_loopback.cpp test_faults.cpp)
target_link_libraries(rrr_test_loopback PRIVATE rrr::system rrr::convert rrr::gtest_main)
target_compile_definitions(rrr_test_loopback PRIVATE
  RRR_STAGE_BIN="$<TARGET_FILE:rrr-stage>" RRR_VISION_BIN="$<TARGET_FILE:rrr-vision>"
  RRR_CONTROLLER_BIN="$<TARGET_FILE:rrr-controller>")
add_dependencies(rrr_test_loopback rrr-stage rrr-vision rrr-controller)
rrr_strict(rrr_test_loopback)
# ctest name -> gtest name. Each runs alone (RRR_ALONE): the processes are pinned to both cores.
set(loopback_tests
  lockstep_across_processes_equals_one_process Loopback.LockstepAcrossProcessesEqualsOneProcess
  real_clock_move_and_latency Loopback.RealClockMoveAndMeasurementLatency
  real_clock_move_at_5ms_and_500us_periods Loopback.RealClockMoveAt5msAnd500usPeriodsInTheProfilesTime
  fault_malformed_traffic_dropped_counted Loopback.MalformedTrafficIsDroppedCountedAndNeverMoves
  fault_vision_killed_mid_move Loopback.VisionKilledMidMoveHoldsThenResumesWithoutAJump
  fault_stage_killed_feedback_gap Loopback.StageKilledControllerHoldsOnTheFeedbackGapThenFails
  fault_controller_restarted Loopback.ControllerRestartedStartsFromTheEncodersAndWaits
  fault_poses_dropped_delayed_duplicated_reordered Faults.DroppedDelayedDuplicatedReorderedPosesAreRefusedAndTheMoveConverges
  fault_one_marker_hidden_stray_reflections Faults.OneMarkerHiddenAndStrayReflectionsGiveFlaggedPosesAndNoWrongOne
  fault_markers_hidden_controller_gives_up Faults.TwoOrThreeMarkersHiddenTheControllerWaitsThenGivesUp
  fault_requests_breaking_a_bound_refused RequestsBreakingABound.*
  fault_measurements_at_format_limits Faults.MeasurementsAtTheFormatLimitsSaturateAndStopWithoutAJump)
while(loopback_tests)
  list(POP_FRONT loopback_tests name gtest)
  add_test(NAME loopback.${name}
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh $<TARGET_FILE:rrr_test_loopback>
                   --gtest_filter=${gtest})
  set_tests_properties(loopback.${name} PROPERTIES TIMEOUT 120 ${RRR_ALONE})
endwhile()

# Logs: lcm-logger / lcm-logplayer and decoding every event with the Java types.
find_package(Java COMPONENTS Development REQUIRED)
find_program(LCM_LOGGER lcm-logger REQUIRED)
set(decoder_dir ${CMAKE_CURRENT_BINARY_DIR}/decoder)
add_custom_command(
  OUTPUT ${decoder_dir}/DecodeLog.class
  COMMAND ${CMAKE_COMMAND} -E make_directory ${decoder_dir}
  COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -cp ${RRR_LCM_JAR_FILE}:${RRR_LCM_JAR} -d ${decoder_dir}
          ${CMAKE_CURRENT_SOURCE_DIR}/DecodeLog.java
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/DecodeLog.java rrr_lcmtypes_java
  VERBATIM)
add_custom_target(rrr_decode_log ALL DEPENDS ${decoder_dir}/DecodeLog.class)
add_test(NAME lcm_log.record_replay_decode
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh ${CMAKE_CURRENT_SOURCE_DIR}/test_lcm_log.sh
                 $<TARGET_FILE_DIR:rrr-stage> $<TARGET_FILE:rrr> ${RRR_LCM_JAR} ${RRR_LCM_JAR_FILE}
                 ${decoder_dir})
set_tests_properties(lcm_log.record_replay_decode PROPERTIES TIMEOUT 120 ${RRR_ALONE})

# Further system tests, each in its own file: atomic records of the experiment and the demo,
# the load test at twice the normal rates, and the stall probe.
include(${CMAKE_CURRENT_SOURCE_DIR}/atomic_writes.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/load_test.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/firmware_loop.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/stall_probe.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/stalls.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/deployment.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/vision_gige.cmake)
include(${CMAKE_CURRENT_SOURCE_DIR}/robustness.cmake)
