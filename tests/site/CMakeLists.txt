# The site file and the state folder (host/site): the library's refusals, precedence and writes,
# and the real programs reading a site (docs/site.md).
add_executable(rrr_test_site test_site.cpp)
target_link_libraries(rrr_test_site PRIVATE rrr::site rrr::gtest_main)
target_compile_definitions(rrr_test_site PRIVATE RRR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
rrr_strict(rrr_test_site)
gtest_discover_tests(rrr_test_site TEST_PREFIX site. DISCOVERY_TIMEOUT 30)

# The real programs (rrr and the four processes) reading a site: each refusal's line and status,
# precedence, the ready line's site, and the state folder through rrr calibrate kinematics --store.
# memq:// throughout, and inside a private network namespace (in_netns.sh) for a program that would
# not take the site's URL. Its twin runs it with a controller that ignores the
# site (drop_site.sh strips --site FILE) and must fail.
add_test(NAME site_programs
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh bash ${CMAKE_CURRENT_SOURCE_DIR}/test_site_programs.sh
                 $<TARGET_FILE:rrr>
                 $<TARGET_FILE:rrr-controller> $<TARGET_FILE:rrr-vision> $<TARGET_FILE:rrr-stage>
                 $<TARGET_FILE:rrr-serial-bridge> ${PROJECT_SOURCE_DIR}/common/models)
set_tests_properties(site_programs PROPERTIES TIMEOUT 120)
add_test(NAME site_programs_twin_controller_ignoring_the_site
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh env DROP_SITE_PROGRAM=$<TARGET_FILE:rrr-controller>
                 bash ${CMAKE_CURRENT_SOURCE_DIR}/test_site_programs.sh $<TARGET_FILE:rrr>
                 ${CMAKE_CURRENT_SOURCE_DIR}/drop_site.sh $<TARGET_FILE:rrr-vision> $<TARGET_FILE:rrr-stage>
                 $<TARGET_FILE:rrr-serial-bridge> ${PROJECT_SOURCE_DIR}/common/models)
set_tests_properties(site_programs_twin_controller_ignoring_the_site PROPERTIES TIMEOUT 120 WILL_FAIL TRUE)
