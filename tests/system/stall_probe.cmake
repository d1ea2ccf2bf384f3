# rrr-stall-probe: its report parses and its figures agree with each other and with the faults
# and run delay the test makes (test_stall_probe.cpp). About 5 s; alone, since it pins two
# spinning children to CPU 0 for a second.
add_executable(rrr_test_stall_probe test_stall_probe.cpp)
target_link_libraries(rrr_test_stall_probe PRIVATE rrr::gtest_main)
target_compile_definitions(rrr_test_stall_probe PRIVATE RRR_STALL_PROBE_BIN="$<TARGET_FILE:rrr-stall-probe>")
add_dependencies(rrr_test_stall_probe rrr-stall-probe)
rrr_strict(rrr_test_stall_probe)
# One row, one process: the probe runs once (the fixture's set-up) for every test of its report.
add_test(NAME stall_probe.report_self_consistent_sees_faults_and_run_delay COMMAND rrr_test_stall_probe)
set_tests_properties(stall_probe.report_self_consistent_sees_faults_and_run_delay PROPERTIES TIMEOUT 60 ${RRR_ALONE})
