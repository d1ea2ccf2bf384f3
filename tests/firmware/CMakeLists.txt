# Tests of the firmware's host side (host/firmware_link/) and of the firmware itself (target/mcu/,
# rrr_mcu_firmware.elf) in QEMU, driven over its serial line and compared with x86.
add_executable(rrr_test_serial_link test_serial_link.cpp)
target_link_libraries(rrr_test_serial_link PRIVATE rrr::firmware_link rrr::gtest_main)
rrr_strict(rrr_test_serial_link)
gtest_discover_tests(rrr_test_serial_link DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)

get_property(_fw GLOBAL PROPERTY RRR_MCU_FIRMWARE)
if(RRR_BUILD_MCU_IMAGE)
  add_executable(rrr_test_firmware_qemu test_firmware_qemu.cpp)
  target_link_libraries(rrr_test_firmware_qemu PRIVATE rrr::firmware_link rrr::shell rrr::core rrr::golden
                        rrr::convert rrr::common rrr::gtest_main)
  target_compile_definitions(rrr_test_firmware_qemu PRIVATE RRR_MCU_FIRMWARE="${_fw}"
                             RRR_QEMU="${RRR_QEMU_ARM}" RRR_FW_LOG_DIR="${CMAKE_CURRENT_BINARY_DIR}")
  add_dependencies(rrr_test_firmware_qemu rrr_mcu)
  rrr_strict(rrr_test_firmware_qemu)
  # QEMU's STM32 USART takes one received byte per turn of QEMU's main loop (~10 kB/s on this
  # machine): a lockstep tick with ~120 bytes in costs ~10 ms of wall time, so these run minutes.
  gtest_discover_tests(rrr_test_firmware_qemu TEST_FILTER -FirmwareQemuTickCost.* DISCOVERY_TIMEOUT 30
                       PROPERTIES TIMEOUT 900)
  # The tick cost's move runs once (its fixture's set-up) for all the tests of its figures: one
  # row, one process.
  add_test(NAME FirmwareQemu.TickCostAndBytesPerTickOfAnExperimentMove
           COMMAND rrr_test_firmware_qemu --gtest_filter=FirmwareQemuTickCost.*)
  set_tests_properties(FirmwareQemu.TickCostAndBytesPerTickOfAnExperimentMove PROPERTIES TIMEOUT 900)
endif()
