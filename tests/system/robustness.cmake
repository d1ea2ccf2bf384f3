# The correction cycle whatever the model gets wrong: the cases of the robustness map, its short
# version, the early end, a 1 um tolerance and a row with the firmware (test_robustness.sh). The
# models come from one fixture that identifies them with rrr calibrate kinematics --sim.
set(_rb_dir ${CMAKE_CURRENT_BINARY_DIR}/robustness)
set(_rb ${CMAKE_CURRENT_SOURCE_DIR}/test_robustness.sh)
add_test(NAME robustness.identify COMMAND ${_rb} $<TARGET_FILE:rrr> identify ${_rb_dir})
set_tests_properties(robustness.identify PROPERTIES TIMEOUT 300 FIXTURES_SETUP robustness_models)
foreach(case play_cases play_cases_before sibling map_short early_end tolerance)
  add_test(NAME robustness.${case} COMMAND ${_rb} $<TARGET_FILE:rrr> ${case} ${_rb_dir})
  set_tests_properties(robustness.${case} PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED robustness_models)
endforeach()
get_property(_rb_fw GLOBAL PROPERTY RRR_MCU_FIRMWARE)
if(RRR_BUILD_MCU_IMAGE)
  add_test(NAME robustness.firmware_row_identical_to_x86
           COMMAND ${_rb} $<TARGET_FILE:rrr> firmware ${_rb_dir} ${_rb_fw} ${RRR_QEMU_ARM})
  set_tests_properties(robustness.firmware_row_identical_to_x86 PROPERTIES TIMEOUT 600 COST 40
                       FIXTURES_REQUIRED robustness_models)
endif()
