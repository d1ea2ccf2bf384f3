# Toolchain file for 64-bit Arm Linux (Debian's g++-aarch64-linux-gnu, glibc from
# /usr/aarch64-linux-gnu), the hosts beside a stage that are not x86 (a Jetson, a Raspberry
# Pi 5). Usage:
#   cmake -S tests/vision/aarch64 -B build-a64 -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64-linux-gnu.cmake
# Binaries run on x86 under qemu-user (CMAKE_CROSSCOMPILING_EMULATOR, Debian's qemu-user):
# `qemu-aarch64 -L /usr/aarch64-linux-gnu prog`. Only the cross sysroot is searched for headers
# and libraries: /usr/include and /usr/lib hold x86's.
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

find_program(RRR_AARCH64_GXX aarch64-linux-gnu-g++ REQUIRED)
get_filename_component(_rrr_a64_bin ${RRR_AARCH64_GXX} DIRECTORY)
set(CMAKE_C_COMPILER ${_rrr_a64_bin}/aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER ${_rrr_a64_bin}/aarch64-linux-gnu-g++)
set(CMAKE_AR ${_rrr_a64_bin}/aarch64-linux-gnu-ar CACHE FILEPATH "")
set(CMAKE_RANLIB ${_rrr_a64_bin}/aarch64-linux-gnu-ranlib CACHE FILEPATH "")

set(RRR_AARCH64_SYSROOT /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH ${RRR_AARCH64_SYSROOT})
set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

find_program(RRR_QEMU_AARCH64 qemu-aarch64)
if(RRR_QEMU_AARCH64)
  set(CMAKE_CROSSCOMPILING_EMULATOR ${RRR_QEMU_AARCH64} -L ${RRR_AARCH64_SYSROOT})
endif()
