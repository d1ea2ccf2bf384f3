# The firmware in the loop: rrr_mcu_firmware.elf under QEMU as the controller (needs the MCU
# sub-build and qemu-system-arm). Fault rows through its serial line, with rrr-stage and
# rrr-vision as processes in a private network namespace; and the experiment's results.csv with
# the firmware identical to the x86 controller's. All in lockstep, so a row shares the machine
# with other rows (it only runs longer); QEMU's UART takes one byte per turn of its main loop, so
# a lockstep tick costs ~10 ms of wall time.
get_property(_fw GLOBAL PROPERTY RRR_MCU_FIRMWARE)
if(RRR_BUILD_MCU_IMAGE)
  add_executable(rrr_test_firmware_loop test_firmware_loop.cpp)
  target_link_libraries(rrr_test_firmware_loop PRIVATE rrr::system rrr::bridge rrr::firmware_link rrr::wire
                        rrr::convert rrr::gtest_main)
  target_compile_definitions(rrr_test_firmware_loop PRIVATE
    RRR_STAGE_BIN="$<TARGET_FILE:rrr-stage>" RRR_VISION_BIN="$<TARGET_FILE:rrr-vision>"
    RRR_CONTROLLER_BIN="$<TARGET_FILE:rrr-controller>" RRR_FIRMWARE_ELF="${_fw}" RRR_QEMU_BIN="${RRR_QEMU_ARM}")
  add_dependencies(rrr_test_firmware_loop rrr-stage rrr-vision rrr-controller rrr_mcu)
  rrr_strict(rrr_test_firmware_loop)
  set(firmware_loop_tests
    controller_process_equals_x86 FirmwareLoop.ControllerProcessWithTheFirmwareEqualsTheX86CoreInOneProcess
    fault_bad_frames_on_the_serial_line BadFramesOnTheSerialLine.*
    fault_stale_out_of_order_measurements FirmwareLoop.StaleAndOutOfOrderMeasurementsAreRefused
    fault_drive_feedback_lost FirmwareLoop.DriveFeedbackLostStopsMotion
    fault_request_breaking_a_bound FirmwareLoop.RequestsBreakingABoundAreRefusedWithTheLimit
    fault_qemu_killed_restarted FirmwareLoop.QemuKilledAndStartedAgainStartsFromTheEncodersAndWaits)
  while(firmware_loop_tests)
    list(POP_FRONT firmware_loop_tests name gtest)
    add_test(NAME firmware_loop.${name}
             COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh $<TARGET_FILE:rrr_test_firmware_loop>
                     --gtest_filter=${gtest})
    set_tests_properties(firmware_loop.${name} PROPERTIES TIMEOUT 180 COST 20)
  endwhile()

  # rrr experiment with --firmware: results.csv byte for byte the x86 controller's (4 runs).
  add_test(NAME firmware_loop.experiment_results_identical_to_x86
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/firmware_experiment_same_csv.sh $<TARGET_FILE:rrr> ${_fw}
                   ${RRR_QEMU_ARM} ${CMAKE_CURRENT_BINARY_DIR}/firmware_experiment)
  set_tests_properties(firmware_loop.experiment_results_identical_to_x86 PROPERTIES TIMEOUT 300 COST 25)
endif()
