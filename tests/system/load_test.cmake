# Load test: the three real processes on the real clock at twice their normal rates (2 kHz
# servo, 60 fps camera) for minutes, in a private network namespace; nothing dropped, memory
# flat (test_load.cpp says exactly what it checks). The ctest row runs 120 s (RRR_LOAD_DURATION_S);
# scripts/load-test.sh runs it for 600 s.
add_executable(rrr_test_load test_load.cpp)
target_link_libraries(rrr_test_load PRIVATE rrr::system rrr::convert rrr::stall_monitor GTest::gtest)
target_compile_definitions(rrr_test_load PRIVATE
  RRR_STAGE_BIN="$<TARGET_FILE:rrr-stage>" RRR_VISION_BIN="$<TARGET_FILE:rrr-vision>"
  RRR_CONTROLLER_BIN="$<TARGET_FILE:rrr-controller>")
add_dependencies(rrr_test_load rrr-stage rrr-vision rrr-controller)
rrr_strict(rrr_test_load)
# Alone (RUN_SERIAL): the processes are pinned to both cores. 120 s of load, a move's timeout
# at the end and the start-up and drain: well inside 400 s. One row, one process: the run
# happens once (the fixture's set-up) and every test of the fixture checks a property of it.
add_test(NAME load.twice_normal_rates_nothing_dropped_memory_flat
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh $<TARGET_FILE:rrr_test_load> --gtest_filter=Load.*)
set_tests_properties(load.twice_normal_rates_nothing_dropped_memory_flat PROPERTIES
  TIMEOUT 400 ${RRR_ALONE} SKIP_REGULAR_EXPRESSION "\\[  SKIPPED \\]" ENVIRONMENT RRR_LOAD_DURATION_S=120)
