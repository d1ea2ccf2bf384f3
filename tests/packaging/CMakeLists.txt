# The systemd units of packaging/systemd: each one passes `systemd-analyze verify` (a row per
# unit, its ExecStart pointed at the built program: verify_unit.sh), a twin with a typo'd key is
# refused, and the real-time limits they grant agree with the processes' defaults.
set(rrr_units_dir ${PROJECT_SOURCE_DIR}/packaging/systemd)
find_program(RRR_SYSTEMD_ANALYZE systemd-analyze REQUIRED)
foreach(pair rrr-controller.service:rrr-controller rrr-stage.service:rrr-stage rrr-vision.service:rrr-vision
             rrr-serial-bridge.service:rrr-serial-bridge rrr.target: rrr-sim.target: rrr-firmware.target:)
  string(REPLACE ":" ";" pair "${pair}")
  list(GET pair 0 unit)
  list(LENGTH pair n)
  set(program)
  if(n GREATER 1)
    list(GET pair 1 exe)
    if(exe)
      set(program $<TARGET_FILE:${exe}>)
    endif()
  endif()
  add_test(NAME packaging.systemd_verify.${unit}
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/verify_unit.sh ${rrr_units_dir}/${unit} ${program})
endforeach()

# The twin: the controller's unit with LimitRTPRIO misspelt must be refused (verify only warns
# on an unknown key, with status 0: verify_unit.sh counts any output as a refusal).
file(READ ${rrr_units_dir}/rrr-controller.service rrr_unit_text)
string(REPLACE "LimitRTPRIO=" "LimitRTPIRO=" rrr_unit_text "${rrr_unit_text}")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/typo/rrr-controller.service "${rrr_unit_text}")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${rrr_units_dir}/rrr-controller.service)
add_test(NAME packaging.systemd_verify_refuses_a_typo
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/verify_unit.sh --expect-refusal "Unknown key 'LimitRTPIRO'"
                 ${CMAKE_CURRENT_BINARY_DIR}/typo/rrr-controller.service $<TARGET_FILE:rrr-controller>)

add_executable(rrr_test_unit_limits test_unit_limits.cpp)
target_link_libraries(rrr_test_unit_limits PRIVATE rrr_app_common rrr::gtest_main)
target_compile_definitions(rrr_test_unit_limits PRIVATE RRR_UNITS_DIR="${rrr_units_dir}")
rrr_strict(rrr_test_unit_limits)
gtest_discover_tests(rrr_test_unit_limits TEST_PREFIX packaging. DISCOVERY_TIMEOUT 30)

# Installed: cmake --install into a scratch prefix, a project of its own configured, built and run
# against it with find_package(rrr CONFIG), and the installed rrr reading its own share/rrr.
add_test(NAME packaging.install_and_consumer
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_consumer.sh ${PROJECT_BINARY_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/consumer)
set_tests_properties(packaging.install_and_consumer PROPERTIES TIMEOUT 300 COST 30)

# The Debian packages: built with CPack from this build and checked by lintian (the fixture), then
# unpacked into a scratch root and run with the source and build trees hidden (a tmpfs over each,
# a private mount namespace) in a private network namespace: rrr --version, a short experiment,
# and the processes moving the stage; and installed with dpkg in a throw-away root, calibrated,
# upgraded: the identified model is still there and in use.
set(rrr_debs ${CMAKE_CURRENT_BINARY_DIR}/debs)
add_test(NAME packaging.packages_built_and_lintian_clean
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/make_packages.sh ${PROJECT_BINARY_DIR} ${rrr_debs})
# CPU work with no timing in it: beside the other rows (COST: started early).
set_tests_properties(packaging.packages_built_and_lintian_clean PROPERTIES TIMEOUT 600 FIXTURES_SETUP rrr_debs COST 40)
add_test(NAME packaging.packages_run_with_the_trees_hidden
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_packages.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${RRR_VERSION} ${rrr_debs})
set_tests_properties(packaging.packages_run_with_the_trees_hidden PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED rrr_debs ${RRR_ALONE})
add_test(NAME packaging.upgrade_keeps_the_identified_model
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_upgrade.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${RRR_VERSION} ${rrr_debs})
set_tests_properties(packaging.upgrade_keeps_the_identified_model PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED rrr_debs COST 20)
