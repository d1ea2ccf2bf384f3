# Toolchain file for the ARM Cortex-M4 (arm-none-eabi-gcc, newlib). Usage:
#   cmake -S target -B build-mcu -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi-cortex-m4.cmake
# Soft-float ABI by default so that any floating point that crept into the core would show up
# as __aeabi_d* / __aeabi_f* helper calls in the image (a ctest looks for them).
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

find_program(RRR_ARM_GCC arm-none-eabi-gcc REQUIRED)
get_filename_component(_rrr_arm_bin ${RRR_ARM_GCC} DIRECTORY)
set(CMAKE_C_COMPILER ${_rrr_arm_bin}/arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER ${_rrr_arm_bin}/arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER ${_rrr_arm_bin}/arm-none-eabi-gcc)
set(CMAKE_AR ${_rrr_arm_bin}/arm-none-eabi-ar CACHE FILEPATH "")
set(CMAKE_RANLIB ${_rrr_arm_bin}/arm-none-eabi-ranlib CACHE FILEPATH "")
set(CMAKE_SIZE ${_rrr_arm_bin}/arm-none-eabi-size CACHE FILEPATH "")
set(CMAKE_NM ${_rrr_arm_bin}/arm-none-eabi-nm CACHE FILEPATH "")
set(CMAKE_OBJCOPY ${_rrr_arm_bin}/arm-none-eabi-objcopy CACHE FILEPATH "")

set(RRR_MCU_FLOAT_ABI soft CACHE STRING "-mfloat-abi for the Cortex-M4 image (soft, softfp, hard)")
set(_rrr_cpu "-mcpu=cortex-m4 -mthumb -mfloat-abi=${RRR_MCU_FLOAT_ABI}")
if(NOT RRR_MCU_FLOAT_ABI STREQUAL "soft")
  string(APPEND _rrr_cpu " -mfpu=fpv4-sp-d16")
endif()
set(CMAKE_C_FLAGS_INIT "${_rrr_cpu} -ffunction-sections -fdata-sections")
set(CMAKE_CXX_FLAGS_INIT "${_rrr_cpu} -ffunction-sections -fdata-sections -fno-exceptions -fno-rtti -fno-threadsafe-statics -fno-use-cxa-atexit")
set(CMAKE_ASM_FLAGS_INIT "${_rrr_cpu}")
set(CMAKE_EXE_LINKER_FLAGS_INIT "${_rrr_cpu} -nostartfiles --specs=nano.specs -Wl,--gc-sections")

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
