# The detector's vector kernels (host/vision/src/scan_kernels.cpp, the project's own file) and
# their agreement test (tests/vision/test_scan_kernels.cpp) cross-compiled for aarch64, once per
# Highway target there is on aarch64, to run on x86 under qemu-user. A standalone project,
# configured and built by tests/vision/aarch64/run.sh for the ctest rows vision.aarch64_kernels.*
# (docs/vision.md, "On Arm hosts"):
#   cmake -S tests/vision/aarch64 -B build/a64 -G Ninja -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64-linux-gnu.cmake
#
# Highway: Debian has no arm64 libhwy here, and its headers are the same for every architecture,
# so a copy of them is staged into this build's own include folder (not /usr/include, whose
# glibc headers are x86's), and each kernel library is compiled for the one target its -march
# gives (HWY_COMPILE_ONLY_STATIC): dispatch is then a direct call and nothing needs libhwy.so
# (run.sh checks that). GoogleTest, the project's main and the test are compiled once for
# baseline armv8-a and linked with each kernel library.
cmake_minimum_required(VERSION 3.20)
project(rrr_vision_kernels_aarch64 LANGUAGES C CXX)

if(NOT CMAKE_SYSTEM_PROCESSOR STREQUAL "aarch64")
  message(FATAL_ERROR "configure with -DCMAKE_TOOLCHAIN_FILE=cmake/aarch64-linux-gnu.cmake")
endif()

get_filename_component(_root ${CMAKE_CURRENT_SOURCE_DIR}/../../.. ABSOLUTE)
set(RRR_HWY_HEADERS /usr/include/hwy CACHE PATH "Google Highway's headers (libhwy-dev), staged into the build")
set(RRR_GTEST_SOURCE /usr/src/googletest CACHE PATH "GoogleTest's sources (Debian's googletest package)")
foreach(_p ${RRR_HWY_HEADERS}/highway.h ${RRR_GTEST_SOURCE}/googletest/CMakeLists.txt)
  if(NOT EXISTS ${_p})
    message(FATAL_ERROR "${_p} not found (bash scripts/install-deps.sh installs libhwy-dev and googletest)")
  endif()
endforeach()

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
add_compile_options(-march=armv8-a)

# Highway's headers, staged (copied again at each configure if they changed).
set(_staged ${CMAKE_BINARY_DIR}/include)
file(COPY ${RRR_HWY_HEADERS} DESTINATION ${_staged})

# GoogleTest from Debian's sources. GCC 12 warns inside libstdc++ for gtest.cc at -O3
# (-Wrestrict, GCC PR105651): not ours, kept out of the log.
set(BUILD_GMOCK OFF CACHE BOOL "" FORCE)
set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
add_subdirectory(${RRR_GTEST_SOURCE} googletest EXCLUDE_FROM_ALL)
target_compile_options(gtest PRIVATE -Wno-restrict)

# The project's main (a run that selects no test fails) and the agreement test.
add_library(rrr_a64_test_objects OBJECT ${_root}/tests/support/gtest_main.cpp
                                        ${_root}/tests/vision/test_scan_kernels.cpp)
target_include_directories(rrr_a64_test_objects PRIVATE ${_root}/host/vision/src)
target_link_libraries(rrr_a64_test_objects PUBLIC GTest::gtest)
target_compile_options(rrr_a64_test_objects PRIVATE -Wall -Wextra -Werror)

# rrr_test_scan_kernels_<flavour>: the test on the kernels from `source` compiled with `flags`.
function(rrr_a64_kernel_test flavour source)
  set(_t rrr_test_scan_kernels_${flavour})
  add_library(${_t}_kernels STATIC ${source})
  target_include_directories(${_t}_kernels PRIVATE ${_root}/host/vision/src)
  target_include_directories(${_t}_kernels SYSTEM PRIVATE ${_staged})
  target_compile_definitions(${_t}_kernels PRIVATE HWY_COMPILE_ONLY_STATIC=1)
  target_compile_options(${_t}_kernels PRIVATE ${ARGN} -O3 -Wall -Wextra -Werror)
  add_executable(${_t} $<TARGET_OBJECTS:rrr_a64_test_objects>)
  target_link_libraries(${_t} PRIVATE ${_t}_kernels GTest::gtest)
endfunction()

# Highway 1.0.3's aarch64 targets. SVE and SVE2 take the CPU's vector length at run time;
# SVE_256 and SVE2_128 are compiled for one length (Neoverse V1, N2), as the library's run-time
# dispatch would choose them on such a CPU.
set(_kernels ${_root}/host/vision/src/scan_kernels.cpp)
rrr_a64_kernel_test(neon ${_kernels} -march=armv8-a)
rrr_a64_kernel_test(sve ${_kernels} -march=armv8.2-a+sve)
rrr_a64_kernel_test(sve2 ${_kernels} -march=armv9-a)
rrr_a64_kernel_test(sve_256 ${_kernels} -march=armv8.2-a+sve -msve-vector-bits=256)
rrr_a64_kernel_test(sve2_128 ${_kernels} -march=armv9-a -msve-vector-bits=128)

# The kernels as a native arm64 build with Debian's arm64 libhwy compiles them: every target,
# run-time dispatch. Compiled only (it would link libhwy.so for hwy::SupportedTargets): run.sh
# checks that all five targets are in the object.
add_library(rrr_a64_kernels_dispatch OBJECT ${_kernels})
target_include_directories(rrr_a64_kernels_dispatch PRIVATE ${_root}/host/vision/src)
target_include_directories(rrr_a64_kernels_dispatch SYSTEM PRIVATE ${_staged})
target_compile_options(rrr_a64_kernels_dispatch PRIVATE -O3 -Wall -Wextra -Werror)

# The twins: the same test on a copy of the kernels whose vector first_above forgets the pixels
# after its last whole vector (the n % lanes a row leaves), a bug that shows at every vector
# width. They must fail. If the kernel's text no longer holds the loop this edits, no twin is
# built and the twins' rows fail saying so (run.sh).
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_kernels})
file(READ ${_kernels} _src)
set(_tail "  return i + scalar_loops::first_above(row + i, n - i, thr);\n}\nint FirstAboveU8")
string(FIND "${_src}" "${_tail}" _at)
if(_at LESS 0)
  message(WARNING "the twins' bug no longer applies: scan_kernels.cpp has no scalar remainder before "
                  "FirstAboveU8 (update the twin in tests/vision/aarch64/CMakeLists.txt)")
  file(REMOVE ${CMAKE_BINARY_DIR}/rrr_test_scan_kernels_neon_twin ${CMAKE_BINARY_DIR}/rrr_test_scan_kernels_sve_twin)
else()
  string(REPLACE "${_tail}" "  return n;\n}\nint FirstAboveU8" _src "${_src}")
  file(WRITE ${CMAKE_BINARY_DIR}/twin/scan_kernels.cpp.new "${_src}")
  file(COPY_FILE ${CMAKE_BINARY_DIR}/twin/scan_kernels.cpp.new ${CMAKE_BINARY_DIR}/twin/scan_kernels.cpp
       ONLY_IF_DIFFERENT)
  rrr_a64_kernel_test(neon_twin ${CMAKE_BINARY_DIR}/twin/scan_kernels.cpp -march=armv8-a)
  rrr_a64_kernel_test(sve_twin ${CMAKE_BINARY_DIR}/twin/scan_kernels.cpp -march=armv8.2-a+sve)
endif()
