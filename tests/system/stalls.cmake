# Stalls (issue "keeps positioning through stalls"): each process stopped with SIGSTOP during a
# move on the real clock, one ctest row per process and pause, inside a private network
# namespace (in_netns.sh). Each runs alone: the processes are pinned to the two cores.
add_executable(rrr_test_stalls test_stalls.cpp)
target_link_libraries(rrr_test_stalls PRIVATE rrr::system rrr::convert rrr::gtest_main)
target_compile_definitions(rrr_test_stalls PRIVATE
  RRR_STAGE_BIN="$<TARGET_FILE:rrr-stage>" RRR_VISION_BIN="$<TARGET_FILE:rrr-vision>"
  RRR_CONTROLLER_BIN="$<TARGET_FILE:rrr-controller>")
add_dependencies(rrr_test_stalls rrr-stage rrr-vision rrr-controller)
rrr_strict(rrr_test_stalls)
foreach(row controller_50ms controller_200ms controller_500ms controller_1500ms_beyond_limit
            stage_50ms stage_200ms stage_500ms stage_2500ms_beyond_limit
            vision_50ms vision_200ms vision_500ms vision_2500ms_beyond_limit)
  add_test(NAME stall.${row}
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh $<TARGET_FILE:rrr_test_stalls>
                   --gtest_filter=Rows/Stalls.TheMoveGoesOnOrFailsWithItsReasonAndTheNextConverges/${row})
  set_tests_properties(stall.${row} PROPERTIES TIMEOUT 120 ${RRR_ALONE})
endforeach()
