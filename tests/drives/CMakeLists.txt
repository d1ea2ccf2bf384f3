# `rrr drives check` against rrr-stage: healthy (every requirement met, exit 0, a restart seen by
# its new boot id), refused while another check (a publisher on RRR_SERVO) runs, and against each
# fault rrr-stage injects (--break): exactly that fault's requirement NOT MET, exit 20. The twin
# expects a fault from a healthy stage and must fail. Real clock, udpm ttl=0 inside a private
# network namespace; each row runs alone (the feedback rate is a real-time figure).
set(script ${CMAKE_CURRENT_SOURCE_DIR}/test_drive_check.sh)
function(drive_check_row name expect break)
  add_test(NAME drive_check.${name}
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh ${script} $<TARGET_FILE_DIR:rrr-stage> $<TARGET_FILE:rrr>
                   ${expect} ${break} ${ARGN})
  set_tests_properties(drive_check.${name} PROPERTIES TIMEOUT 60 ${RRR_ALONE})
endfunction()
drive_check_row(healthy_with_restart healthy none restart)
drive_check_row(refused_while_servo_busy busy none)
foreach(fault late-feedback no-feedback wrong-sign no-hold seq-repeat wrong-scale)
  drive_check_row(${fault} ${fault} ${fault})
endforeach()
drive_check_row(same-boot-id same-boot-id same-boot-id restart)
drive_check_row(twin_a_healthy_stage_is_no_wrong_sign wrong-sign none)
set_tests_properties(drive_check.twin_a_healthy_stage_is_no_wrong_sign PROPERTIES WILL_FAIL TRUE)

# The verdicts as a pure function of a record (no processes).
add_executable(rrr_test_drive_check test_evaluate.cpp)
target_link_libraries(rrr_test_drive_check PRIVATE rrr::drive_check rrr::gtest_main)
rrr_strict(rrr_test_drive_check)
gtest_discover_tests(rrr_test_drive_check TEST_PREFIX drive_check.)
