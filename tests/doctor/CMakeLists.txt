# rrr doctor (host/doctor): its judgments from given figures, and the command against a healthy
# simulated system and against each fault it names (test_doctor.sh).
add_executable(rrr_test_doctor_checks test_checks.cpp)
target_link_libraries(rrr_test_doctor_checks PRIVATE rrr::doctor rrr::gtest_main)
rrr_strict(rrr_test_doctor_checks)
gtest_discover_tests(rrr_test_doctor_checks TEST_PREFIX doctor. DISCOVERY_TIMEOUT 30)

# The command against a healthy simulated system and each fault; the stand-in process publishes
# a heartbeat (RRR_PROCESS) with another version, a clock that is off, or none at all.
add_executable(rrr_test_doctor_fake_process fake_process.cpp)
target_link_libraries(rrr_test_doctor_fake_process PRIVATE rrr::runtime rrr::lcmtypes)
rrr_strict(rrr_test_doctor_fake_process)
add_test(NAME doctor.healthy_system_and_each_fault
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh ${CMAKE_CURRENT_SOURCE_DIR}/test_doctor.sh
                 $<TARGET_FILE:rrr> $<TARGET_FILE:rrr-stage> $<TARGET_FILE:rrr-controller>
                 $<TARGET_FILE:rrr-vision> $<TARGET_FILE:rrr_test_doctor_fake_process> ${PROJECT_SOURCE_DIR}/packaging/systemd)
set_tests_properties(doctor.healthy_system_and_each_fault PROPERTIES TIMEOUT 120 ${RRR_ALONE})
# Its twin: the site's faults with a doctor that ignores --site (tests/site/drop_site.sh strips
# it): the refused site then goes unseen, and the row must say so.
add_test(NAME doctor.twin_ignoring_the_site_misses_its_faults
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh env DOCTOR_ONLY=site DROP_SITE_PROGRAM=$<TARGET_FILE:rrr>
                 ${CMAKE_CURRENT_SOURCE_DIR}/test_doctor.sh ${PROJECT_SOURCE_DIR}/tests/site/drop_site.sh
                 $<TARGET_FILE:rrr-stage> $<TARGET_FILE:rrr-controller> $<TARGET_FILE:rrr-vision>
                 $<TARGET_FILE:rrr_test_doctor_fake_process> ${PROJECT_SOURCE_DIR}/packaging/systemd)
set_tests_properties(doctor.twin_ignoring_the_site_misses_its_faults PROPERTIES TIMEOUT 60 ${RRR_ALONE}
                     PASS_REGULAR_EXPRESSION "FAIL: bad_key: exit status 0, expected 16")
