# Tests of the control core (target/): unit tests against the double reference of common/, the
# golden-scenario comparison between x86 and the Cortex-M4 image, the symbol proofs, the
# footprint limits, and the benchmark rrr_bench_core.
add_executable(rrr_test_core
  test_ik.cpp
  test_fuzzy.cpp
  test_pi.cpp
  test_trig.cpp
  test_profile.cpp
  test_controller.cpp
  test_golden_models.cpp
  test_conditioning.cpp
  test_intake.cpp
  test_service.cpp
  test_backlash.cpp
  test_approach.cpp
  test_shell.cpp
)
target_link_libraries(rrr_test_core PRIVATE rrr::core rrr::shell rrr::golden rrr::common rrr::convert rrr::gtest_main)
rrr_strict(rrr_test_core)
gtest_discover_tests(rrr_test_core DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)

# The wire layer (target/wire/): the codec against lcm-gen's C++, the framing against a reference
# COBS and CRC-32.
add_executable(rrr_test_wire test_wire.cpp)
target_link_libraries(rrr_test_wire PRIVATE rrr::wire rrr::lcmtypes rrr::gtest_main)
rrr_strict(rrr_test_wire)
gtest_discover_tests(rrr_test_wire DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)

set(_cmake_dir ${CMAKE_CURRENT_LIST_DIR}/../../cmake)
set(_forbidden "malloc;free;calloc;realloc;_sbrk;_sbrk_r;_malloc_r;_free_r;_Znwm;_Znam;_ZdlPv;_ZdaPv;_ZdlPvm;_ZdaPvm;_Znwj;_Znaj;__cxa_throw;__cxa_allocate_exception")

# Allocation- and exception-free: the x86 core library.
add_test(NAME rrr_core_x86_no_alloc_symbols
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DFILE=$<TARGET_FILE:rrr_core> "-DFORBID=${_forbidden}"
          -P ${_cmake_dir}/RrrSymbolCheck.cmake)
# The checker itself must be able to fail: common/ uses std::vector and std::string.
add_test(NAME rrr_symbol_check_detects_allocation
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DFILE=$<TARGET_FILE:rrr_common> "-DFORBID=${_forbidden}"
          -P ${_cmake_dir}/RrrSymbolCheck.cmake)
set_tests_properties(rrr_symbol_check_detects_allocation PROPERTIES WILL_FAIL TRUE)
add_test(NAME rrr_wire_x86_no_alloc_symbols
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DFILE=$<TARGET_FILE:rrr_wire> "-DFORBID=${_forbidden}"
          -P ${_cmake_dir}/RrrSymbolCheck.cmake)

get_property(_image GLOBAL PROPERTY RRR_MCU_IMAGE)
get_property(_mcu_core GLOBAL PROPERTY RRR_MCU_CORE_LIB)
get_property(_mcu_dir GLOBAL PROPERTY RRR_MCU_BUILD_DIR)
# The tools (RRR_ARM_GCC, RRR_ARM_NM, RRR_ARM_SIZE, RRR_QEMU_ARM) are found, and required, in target/.
if(RRR_BUILD_MCU_IMAGE)
  add_test(NAME rrr_mcu_image_no_alloc_symbols
    COMMAND ${CMAKE_COMMAND} -DNM=${RRR_ARM_NM} -DFILE=${_image} "-DFORBID=${_forbidden}"
            -P ${_cmake_dir}/RrrSymbolCheck.cmake)
  # -mfloat-abi=soft: any float or double in the image would call these helpers.
  add_test(NAME rrr_mcu_image_no_soft_float
    COMMAND ${CMAKE_COMMAND} -DNM=${RRR_ARM_NM} -DFILE=${_image} "-DFORBID=" "-DFORBID_PREFIX=__aeabi_d;__aeabi_f"
            -P ${_cmake_dir}/RrrSymbolCheck.cmake)
  # ... and the soft-float check can fail: libgcc for this ABI defines them.
  execute_process(COMMAND ${RRR_ARM_GCC} -mcpu=cortex-m4 -mthumb -mfloat-abi=soft -print-libgcc-file-name
                  OUTPUT_VARIABLE _libgcc OUTPUT_STRIP_TRAILING_WHITESPACE)
  add_test(NAME rrr_soft_float_check_detects_helpers
    COMMAND ${CMAKE_COMMAND} -DNM=${RRR_ARM_NM} -DFILE=${_libgcc} "-DFORBID=" "-DFORBID_PREFIX=__aeabi_d;__aeabi_f"
            -P ${_cmake_dir}/RrrSymbolCheck.cmake)
  set_tests_properties(rrr_soft_float_check_detects_helpers PROPERTIES WILL_FAIL TRUE)
  add_test(NAME rrr_mcu_core_no_alloc_symbols
    COMMAND ${CMAKE_COMMAND} -DNM=${RRR_ARM_NM} -DFILE=${_mcu_core} "-DFORBID=${_forbidden}"
            "-DFORBID_PREFIX=__aeabi_d;__aeabi_f" -P ${_cmake_dir}/RrrSymbolCheck.cmake)
  # The wire layer as cross-compiled for the firmware: no allocation, no soft-float helper.
  add_test(NAME rrr_mcu_wire_no_alloc_symbols
    COMMAND ${CMAKE_COMMAND} -DNM=${RRR_ARM_NM} -DFILE=${_mcu_dir}/librrr_wire.a "-DFORBID=${_forbidden}"
            "-DFORBID_PREFIX=__aeabi_d;__aeabi_f" -P ${_cmake_dir}/RrrSymbolCheck.cmake)
  add_test(NAME rrr_mcu_footprint
    COMMAND ${CMAKE_COMMAND} -DSIZE=${RRR_ARM_SIZE} -DIMAGE=${_image} -DCORE_LIB=${_mcu_core}
            -DOBJECT_LIST=${_mcu_dir}/rrr_mcu_image.objects -DENFORCE=ON -DMAX_CORE_FLASH=65536 -DMAX_RAM=16384 -DMAX_FRAME=1024
            -P ${_cmake_dir}/RrrFootprint.cmake)
  # The controller firmware (rrr_mcu_firmware.elf): the same proofs on the image that runs the
  # controller, its stack frames those of its own objects (rrr_mcu_firmware.objects, from the sub-build).
  get_property(_firmware GLOBAL PROPERTY RRR_MCU_FIRMWARE)
  add_test(NAME rrr_mcu_firmware_no_alloc_symbols
    COMMAND ${CMAKE_COMMAND} -DNM=${RRR_ARM_NM} -DFILE=${_firmware} "-DFORBID=${_forbidden}"
            -P ${_cmake_dir}/RrrSymbolCheck.cmake)
  add_test(NAME rrr_mcu_firmware_no_soft_float
    COMMAND ${CMAKE_COMMAND} -DNM=${RRR_ARM_NM} -DFILE=${_firmware} "-DFORBID=" "-DFORBID_PREFIX=__aeabi_d;__aeabi_f"
            -P ${_cmake_dir}/RrrSymbolCheck.cmake)
  # ... and those checks read the firmware itself: its USART1 handler and service_tick, which
  # the golden image does not have, are found when forbidden.
  add_test(NAME rrr_mcu_firmware_symbol_check_reads_the_firmware
    COMMAND ${CMAKE_COMMAND} -DNM=${RRR_ARM_NM} -DFILE=${_firmware} "-DFORBID=USART1_IRQHandler"
            "-DFORBID_PREFIX=_ZN3rrr4core12service_tick" -P ${_cmake_dir}/RrrSymbolCheck.cmake)
  set_tests_properties(rrr_mcu_firmware_symbol_check_reads_the_firmware PROPERTIES WILL_FAIL TRUE)
  add_test(NAME rrr_mcu_firmware_footprint
    COMMAND ${CMAKE_COMMAND} -DSIZE=${RRR_ARM_SIZE} -DIMAGE=${_firmware} -DCORE_LIB=${_mcu_core}
            -DOBJECT_LIST=${_mcu_dir}/rrr_mcu_firmware.objects -DENFORCE=ON -DMAX_CORE_FLASH=65536 -DMAX_RAM=16384
            -DMAX_FRAME=1024 -P ${_cmake_dir}/RrrFootprint.cmake)
  # ... and the footprint check can fail on it: its RAM (static + 4 KiB stack) is over 8 KiB.
  add_test(NAME rrr_mcu_firmware_footprint_check_detects_excess
    COMMAND ${CMAKE_COMMAND} -DSIZE=${RRR_ARM_SIZE} -DIMAGE=${_firmware} -DCORE_LIB=${_mcu_core}
            -DOBJECT_LIST=${_mcu_dir}/rrr_mcu_firmware.objects -DENFORCE=ON -DMAX_CORE_FLASH=65536 -DMAX_RAM=8192
            -DMAX_FRAME=1024 -P ${_cmake_dir}/RrrFootprint.cmake)
  set_tests_properties(rrr_mcu_firmware_footprint_check_detects_excess PROPERTIES WILL_FAIL TRUE)
  add_test(NAME rrr_golden_x86_vs_cortex_m4
    COMMAND ${CMAKE_COMMAND} -DHOST=$<TARGET_FILE:rrr_golden_host> -DQEMU=${RRR_QEMU_ARM}
            -DIMAGE=${_image} -DOUT_DIR=${CMAKE_CURRENT_BINARY_DIR} -DQEMU_TIMEOUT=60
            -P ${_cmake_dir}/RrrGoldenCompare.cmake)
  set_tests_properties(rrr_golden_x86_vs_cortex_m4 PROPERTIES TIMEOUT 90)
endif()

# Benchmark: fixed point against the double reference, in one run (see bench_core.cpp).
add_executable(rrr_bench_core bench_core.cpp)
target_link_libraries(rrr_bench_core PRIVATE rrr::core rrr::golden rrr::common rrr::convert benchmark::benchmark)
rrr_strict(rrr_bench_core)

# The same core and golden sources, and the same tests, built with -fsanitize=undefined,address
# (signed overflow, shifts, out-of-bounds: any UB aborts the run). One ctest runs them all.
option(RRR_CORE_SANITIZER_TESTS "Also build and run the core tests under UBSan + ASan" ON)
if(RRR_CORE_SANITIZER_TESTS)
  set(_san -fsanitize=undefined,address -fno-sanitize-recover=all -fno-omit-frame-pointer)
  foreach(lib rrr_core rrr_golden rrr_wire rrr_shell)
    get_target_property(_srcs ${lib} SOURCES)
    get_target_property(_dir ${lib} SOURCE_DIR)
    list(TRANSFORM _srcs PREPEND ${_dir}/)
    add_library(${lib}_sanitized STATIC ${_srcs})
    target_include_directories(${lib}_sanitized PUBLIC ${_dir}/include ${_dir}/golden)
    target_link_libraries(${lib}_sanitized PUBLIC rrr_core_messages)  # generated from lcmtypes/
    target_compile_options(${lib}_sanitized PRIVATE ${_san})
    rrr_strict_core(${lib}_sanitized)
  endforeach()
  target_link_libraries(rrr_wire_sanitized PUBLIC rrr_core_sanitized)
  target_link_libraries(rrr_golden_sanitized PUBLIC rrr_core_sanitized rrr_wire_sanitized)
  target_link_libraries(rrr_shell_sanitized PUBLIC rrr_core_sanitized rrr_wire_sanitized)
  get_target_property(_test_srcs rrr_test_core SOURCES)
  add_executable(rrr_test_core_sanitized ${_test_srcs})
  target_compile_options(rrr_test_core_sanitized PRIVATE ${_san})
  target_link_options(rrr_test_core_sanitized PRIVATE ${_san})
  target_link_libraries(rrr_test_core_sanitized PRIVATE rrr_golden_sanitized rrr_shell_sanitized rrr::common rrr::gtest_main)
  # The host conversions' header only: linking rrr::convert would bring the unsanitized core.
  target_include_directories(rrr_test_core_sanitized PRIVATE ${PROJECT_SOURCE_DIR}/host/convert/include)
  rrr_strict(rrr_test_core_sanitized)
  add_test(NAME rrr_core_tests_ubsan_asan COMMAND rrr_test_core_sanitized)
  set_tests_properties(rrr_core_tests_ubsan_asan PROPERTIES TIMEOUT 120
                       ENVIRONMENT "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1;ASAN_OPTIONS=detect_leaks=1")
  add_executable(rrr_test_wire_sanitized test_wire.cpp)
  target_compile_options(rrr_test_wire_sanitized PRIVATE ${_san})
  target_link_options(rrr_test_wire_sanitized PRIVATE ${_san})
  target_link_libraries(rrr_test_wire_sanitized PRIVATE rrr_wire_sanitized rrr::lcmtypes rrr::gtest_main)
  rrr_strict(rrr_test_wire_sanitized)
  add_test(NAME rrr_wire_tests_ubsan_asan COMMAND rrr_test_wire_sanitized)
  set_tests_properties(rrr_wire_tests_ubsan_asan PROPERTIES TIMEOUT 120
                       ENVIRONMENT "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1;ASAN_OPTIONS=detect_leaks=1")
endif()

# The core's subcommands of the `rrr` binary (runner shared with tests/host).
add_executable(rrr_test_cli_core test_cli_core.cpp ../host/cli_runner.cpp)
target_include_directories(rrr_test_cli_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../host)
target_link_libraries(rrr_test_cli_core PRIVATE rrr::gtest_main)
target_compile_definitions(rrr_test_cli_core PRIVATE RRR_BIN="$<TARGET_FILE:rrr>"
                                                     RRR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(rrr_test_cli_core rrr)
rrr_strict(rrr_test_cli_core)
gtest_discover_tests(rrr_test_cli_core DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)

# The boot record on the build machine (rrr-boot-record, through the shell's own parser) and the
# flashing script without a board (--dry-run and stand-in tools). Each script exits non-zero unless
# every one of its checks ran.
add_test(NAME rrr_boot_record_round_trip
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_boot_record.sh $<TARGET_FILE:rrr-boot-record>)
add_test(NAME rrr_flash_firmware_dry_run
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/test_flash_firmware.sh ${PROJECT_SOURCE_DIR}/scripts/flash-firmware.sh
          $<TARGET_FILE:rrr-boot-record>)
set_tests_properties(rrr_boot_record_round_trip rrr_flash_firmware_dry_run PROPERTIES TIMEOUT 60)

# A test binary run with a filter that selects nothing fails (tests/support/gtest_main.cpp), so a
# hand-listed ctest row cannot stay green after its test was renamed.
add_test(NAME rrr_gtest_run_selecting_no_test_fails COMMAND rrr_test_wire --gtest_filter=No.SuchTest)
set_tests_properties(rrr_gtest_run_selecting_no_test_fails PROPERTIES WILL_FAIL TRUE)
