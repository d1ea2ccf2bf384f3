# The fixed-point control core: pure, allocation-free, no host dependencies.
# Buildable on its own (cmake -S target -B build-t), as part of the project, and cross-compiled
# for the Cortex-M4 with cmake/arm-none-eabi-cortex-m4.cmake (which also builds the MCU image).
cmake_minimum_required(VERSION 3.25)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(rrr_target LANGUAGES C CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
  endif()
endif()
include(${CMAKE_CURRENT_LIST_DIR}/../cmake/RrrWarnings.cmake)

# ---- the messages: structs and codec field lists generated from lcmtypes/*.lcm --------------
# (rrr::core_messages; generated in this build tree, so the Cortex-M4 sub-build makes its own)
include(${CMAKE_CURRENT_LIST_DIR}/../lcmtypes/core_messages.cmake)

# ---- the core -------------------------------------------------------------------------------
add_library(rrr_core STATIC
  src/kinematics.cpp
  src/fuzzy.cpp
  src/pi.cpp
  src/profile.cpp
  src/controller.cpp
  src/conditioning.cpp
  src/intake.cpp
  src/service.cpp
)
add_library(rrr::core ALIAS rrr_core)
target_include_directories(rrr_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rrr_core PUBLIC rrr_core_messages)
target_compile_features(rrr_core PUBLIC cxx_std_20)
rrr_strict_core(rrr_core)

# ---- the wire: LCM's binary encoding of the controller's messages and the serial framing -----
# (allocation-free; the firmware's codec, also used by the x86 shell and rrr-serial-bridge)
add_library(rrr_wire STATIC
  wire/lcm_codec.cpp
  wire/frame.cpp
)
add_library(rrr::wire ALIAS rrr_wire)
target_include_directories(rrr_wire PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rrr_wire PUBLIC rrr_core)
rrr_strict_core(rrr_wire)

# ---- the firmware's shell: bytes on the serial line <-> service_tick, and the boot configuration
# (allocation-free; the firmware's, and on x86 the reference its QEMU tests compare against)
add_library(rrr_shell STATIC
  shell/shell.cpp
  shell/boot_config.cpp
)
add_library(rrr::shell ALIAS rrr_shell)
target_include_directories(rrr_shell PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rrr_shell PUBLIC rrr_core rrr_wire)
rrr_strict_core(rrr_shell)

# ---- golden scenarios and the scripted plant: same sources on x86 and in the MCU image -------
add_library(rrr_golden STATIC
  golden/builtin_models.cpp
  golden/scripted_plant.cpp
  golden/golden.cpp
  golden/service_bench.cpp
  golden/service_scenarios.cpp
)
add_library(rrr::golden ALIAS rrr_golden)
target_include_directories(rrr_golden PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/golden)
target_link_libraries(rrr_golden PUBLIC rrr_core rrr_wire)
rrr_strict_core(rrr_golden)

if(CMAKE_CROSSCOMPILING)
  # ---- the STM32F405 images (this directory configured with the toolchain file) -------------
  # Both run on the chip and in QEMU's netduinoplus2 (its STM32F405 model): mcu/stm32f405.ld.
  set(_ld ${CMAKE_CURRENT_SOURCE_DIR}/mcu/stm32f405.ld)
  foreach(t rrr_core rrr_wire rrr_shell rrr_golden)
    target_compile_options(${t} PRIVATE -fstack-usage)
  endforeach()
  add_executable(rrr_mcu_image mcu/startup_stm32f405.cpp mcu/golden_main.cpp)
  set_target_properties(rrr_mcu_image PROPERTIES SUFFIX ".elf")
  target_compile_options(rrr_mcu_image PRIVATE -fstack-usage)
  rrr_strict_core(rrr_mcu_image)
  target_link_libraries(rrr_mcu_image PRIVATE rrr_golden)
  target_link_options(rrr_mcu_image PRIVATE -T${_ld} -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/rrr_mcu_image.map)
  set_target_properties(rrr_mcu_image PROPERTIES LINK_DEPENDS ${_ld})
  # An image's objects, as CMake lists them ($<TARGET_OBJECTS>), in IMAGE.objects: the
  # footprint report reads the stack-usage file -fstack-usage writes beside each (X.su for X.o).
  function(rrr_image_objects image)
    set(_objs "")
    foreach(t ${ARGN})
      list(APPEND _objs "$<TARGET_OBJECTS:${t}>")
    endforeach()
    file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/${image}.objects CONTENT "${_objs}")
  endfunction()
  rrr_image_objects(rrr_mcu_image rrr_core rrr_wire rrr_golden rrr_mcu_image)
  # Printed by every build (not only on relink): flash, RAM, largest -fstack-usage frame.
  add_custom_target(rrr_mcu_footprint_report ALL
    COMMAND ${CMAKE_COMMAND} -DSIZE=${CMAKE_SIZE} -DIMAGE=$<TARGET_FILE:rrr_mcu_image>
            -DCORE_LIB=$<TARGET_FILE:rrr_core> -DOBJECT_LIST=${CMAKE_CURRENT_BINARY_DIR}/rrr_mcu_image.objects
            -P ${CMAKE_CURRENT_LIST_DIR}/../cmake/RrrFootprint.cmake
    DEPENDS rrr_mcu_image
    VERBATIM)

  # ---- the controller firmware: the shell and the core service behind USART1 (mcu/board.hpp) --
  # The built-in model comes from golden/builtin_models.cpp compiled in, not the golden library,
  # so that the firmware's objects (rrr_mcu_firmware.objects) are exactly its own code. Beside the ELF:
  # .bin (st-flash) and .hex, for flashing a board (scripts/flash-firmware.sh).
  add_executable(rrr_mcu_firmware mcu/startup_stm32f405.cpp mcu/board_stm32f405.cpp mcu/firmware_main.cpp
                 golden/builtin_models.cpp)
  set_target_properties(rrr_mcu_firmware PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${_ld})
  target_include_directories(rrr_mcu_firmware PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/golden)
  target_compile_options(rrr_mcu_firmware PRIVATE -fstack-usage)
  rrr_strict_core(rrr_mcu_firmware)
  target_link_libraries(rrr_mcu_firmware PRIVATE rrr_shell rrr_wire rrr_core)
  target_link_options(rrr_mcu_firmware PRIVATE -T${_ld} -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/rrr_mcu_firmware.map)
  add_custom_command(TARGET rrr_mcu_firmware POST_BUILD
    COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:rrr_mcu_firmware> ${CMAKE_CURRENT_BINARY_DIR}/rrr_mcu_firmware.bin
    COMMAND ${CMAKE_OBJCOPY} -O ihex $<TARGET_FILE:rrr_mcu_firmware> ${CMAKE_CURRENT_BINARY_DIR}/rrr_mcu_firmware.hex
    VERBATIM)
  rrr_image_objects(rrr_mcu_firmware rrr_core rrr_wire rrr_shell rrr_mcu_firmware)
  add_custom_target(rrr_mcu_firmware_footprint_report ALL
    COMMAND ${CMAKE_COMMAND} -DSIZE=${CMAKE_SIZE} -DIMAGE=$<TARGET_FILE:rrr_mcu_firmware>
            -DCORE_LIB=$<TARGET_FILE:rrr_core> -DOBJECT_LIST=${CMAKE_CURRENT_BINARY_DIR}/rrr_mcu_firmware.objects
            -P ${CMAKE_CURRENT_LIST_DIR}/../cmake/RrrFootprint.cmake
    DEPENDS rrr_mcu_firmware
    VERBATIM)
else()
  add_executable(rrr_golden_host golden/host_main.cpp)
  target_link_libraries(rrr_golden_host PRIVATE rrr_golden)
  rrr_strict(rrr_golden_host)

  # The boot record the firmware reads from flash sector 11, for scripts/flash-firmware.sh:
  # written and read back by the shell's own make_boot_record and parse_boot_record.
  add_executable(rrr-boot-record tools/boot_record_main.cpp)
  target_link_libraries(rrr-boot-record PRIVATE rrr_shell rrr::version)
  rrr_strict(rrr-boot-record)

  # ---- the same directory cross-compiled for the STM32F405, as a sub-build ------------------
  # The images and their tests (symbols, footprint, golden comparison, QEMU, the firmware in the
  # loop) need the ARM toolchain and QEMU. Without them the configuration stops, unless the user
  # turns the images off, which leaves those tests out and says so.
  option(RRR_BUILD_MCU_IMAGE "Cross-compile the STM32F405 images and run them under QEMU in the tests" ON)
  if(RRR_BUILD_MCU_IMAGE)
    find_program(RRR_ARM_GCC arm-none-eabi-gcc)
    find_program(RRR_ARM_NM arm-none-eabi-nm)
    find_program(RRR_ARM_SIZE arm-none-eabi-size)
    find_program(RRR_QEMU_ARM qemu-system-arm)
    foreach(_tool RRR_ARM_GCC RRR_ARM_NM RRR_ARM_SIZE RRR_QEMU_ARM)
      if(NOT ${_tool})
        message(FATAL_ERROR "${_tool} not found: the controller image needs gcc-arm-none-eabi and "
                            "qemu-system-arm (bash scripts/install-deps.sh installs them); "
                            "-DRRR_BUILD_MCU_IMAGE=OFF builds without the image and its tests")
      endif()
    endforeach()
  else()
    message(WARNING "RRR_BUILD_MCU_IMAGE=OFF: no controller image, and none of its tests (symbols, "
                    "footprint, golden comparison, QEMU, the firmware in the loop)")
  endif()
  if(RRR_BUILD_MCU_IMAGE)
    include(ExternalProject)
    set(_mcu_dir ${CMAKE_CURRENT_BINARY_DIR}/mcu)
    ExternalProject_Add(rrr_mcu
      SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}
      BINARY_DIR ${_mcu_dir}
      CMAKE_ARGS -DCMAKE_TOOLCHAIN_FILE=${CMAKE_CURRENT_LIST_DIR}/../cmake/arm-none-eabi-cortex-m4.cmake
                 -DCMAKE_BUILD_TYPE=Release -DRRR_PYTHON3=${RRR_PYTHON3}
      BUILD_ALWAYS ON
      INSTALL_COMMAND ""
      BUILD_BYPRODUCTS ${_mcu_dir}/rrr_mcu_image.elf ${_mcu_dir}/librrr_core.a
                       ${_mcu_dir}/rrr_mcu_firmware.elf
      USES_TERMINAL_BUILD ON)
    set_property(GLOBAL PROPERTY RRR_MCU_IMAGE ${_mcu_dir}/rrr_mcu_image.elf)
    set_property(GLOBAL PROPERTY RRR_MCU_FIRMWARE ${_mcu_dir}/rrr_mcu_firmware.elf)
    set_property(GLOBAL PROPERTY RRR_MCU_CORE_LIB ${_mcu_dir}/librrr_core.a)
    set_property(GLOBAL PROPERTY RRR_MCU_BUILD_DIR ${_mcu_dir})
  endif()
endif()
