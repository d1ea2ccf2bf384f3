# libFuzzer targets (input hardening): every decode path of the controller and the
# vision service, the model / camera / stage file loaders, and the marker detector on arbitrary
# frames. libFuzzer needs clang, and the project builds with g++, so this directory is two things:
#  - inside the project (add_subdirectory from tests/): probes clang++ for -fsanitize=fuzzer and,
#    when it works, builds this same directory as a clang sub-build (ExternalProject) and adds
#    one ctest per target that fuzzes it for a bounded time over its seed corpus (corpus/<t>/);
#    without clang or libFuzzer the configuration stops (RRR_BUILD_FUZZ=OFF leaves them out, loudly);
#  - configured on its own with clang++ (the sub-build): the fuzz executables, compiled with
#    -fsanitize=fuzzer,address,undefined from only the sources each one needs. Those sources are
#    the real libraries' own lists (SOURCES of rrr_core, rrr_common, rrr_vision), written by the
#    project's configure into fuzz_sources.cmake and read here: the library graph is declared
#    once, in each library's CMakeLists.
# scripts/fuzz.sh runs the same executables for longer.
cmake_minimum_required(VERSION 3.25)

set(RRR_FUZZ_TARGETS fuzz_lcm_decode fuzz_controller_node fuzz_model_yaml fuzz_vision_calibration
    fuzz_measure_frame fuzz_firmware)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  # ---- the clang sub-build ------------------------------------------------------------------
  project(rrr_fuzz LANGUAGES C CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  if(NOT RRR_ROOT OR NOT RRR_LCM_GEN_INCLUDE OR NOT RRR_FUZZ_SOURCES_FILE)
    message(FATAL_ERROR "configure with -DRRR_ROOT=<source tree> -DRRR_LCM_GEN_INCLUDE=<build>/lcmtypes/include "
                        "-DRRR_FUZZ_SOURCES_FILE=<build>/tests/fuzz/fuzz_sources.cmake")
  endif()
  include(${RRR_FUZZ_SOURCES_FILE})  # RRR_FUZZ_SOURCES_<library>: absolute paths
  find_package(Eigen3 3.4 REQUIRED NO_MODULE)
  find_package(yaml-cpp REQUIRED)
  find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
  find_library(LCM_LIBRARY lcm REQUIRED)
  find_path(LCM_INCLUDE_DIR lcm/lcm-cpp.hpp REQUIRED)

  # Everything instrumented for coverage and sanitizers; any UB report aborts (a finding).
  set(_san -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_compile_options(-O1 -gline-tables-only ${_san} -fsanitize=fuzzer-no-link)
  add_link_options(${_san})

  # The fixed-point core and the controller's LCM shell (its inboxes are header-only).
  add_library(fz_controller STATIC ${RRR_FUZZ_SOURCES_rrr_core} ${RRR_FUZZ_SOURCES_rrr_wire}
              ${RRR_FUZZ_SOURCES_rrr_shell}
              ${RRR_ROOT}/host/controller/src/controller_node.cpp
              ${RRR_ROOT}/target/golden/builtin_models.cpp)
  target_include_directories(fz_controller PUBLIC ${RRR_ROOT}/target/include ${RRR_ROOT}/target/golden
                             ${RRR_ROOT}/host/runtime/include ${RRR_ROOT}/host/controller/include)
  target_include_directories(fz_controller SYSTEM PUBLIC ${RRR_LCM_GEN_INCLUDE} ${LCM_INCLUDE_DIR})
  # The core's message structs and field lists, generated here from lcmtypes/ as every build does.
  include(${RRR_ROOT}/lcmtypes/core_messages.cmake)
  target_link_libraries(fz_controller PUBLIC rrr_core_messages)
  # The controller's shell checks requests against the double-precision reference kinematics.
  target_link_libraries(fz_controller PUBLIC ${LCM_LIBRARY} fz_common)

  # Shared kinematics and the model loader.
  add_library(fz_common STATIC ${RRR_FUZZ_SOURCES_rrr_common})
  # (the core's headers: its bounds are the reference's too)
  target_include_directories(fz_common PUBLIC ${RRR_ROOT}/common/include ${RRR_ROOT}/target/include)
  target_link_libraries(fz_common PUBLIC Eigen3::Eigen PRIVATE yaml-cpp)

  # The vision layer.
  find_package(hwy 1.0 REQUIRED CONFIG)
  add_library(fz_vision_kernels STATIC ${RRR_FUZZ_SOURCES_rrr_vision_kernels})
  target_include_directories(fz_vision_kernels PRIVATE ${RRR_ROOT}/host/vision/src)
  target_link_libraries(fz_vision_kernels PUBLIC hwy::hwy)
  add_library(fz_vision STATIC ${RRR_FUZZ_SOURCES_rrr_vision})
  target_include_directories(fz_vision PUBLIC ${RRR_ROOT}/host/vision/include)
  target_include_directories(fz_vision SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
  target_link_libraries(fz_vision PUBLIC fz_common ${OpenCV_LIBS} PRIVATE fz_vision_kernels)

  foreach(t ${RRR_FUZZ_TARGETS})
    add_executable(${t} ${t}.cpp)
    target_link_options(${t} PRIVATE -fsanitize=fuzzer)
  endforeach()
  target_include_directories(fuzz_lcm_decode SYSTEM PRIVATE ${RRR_LCM_GEN_INCLUDE} ${LCM_INCLUDE_DIR})
  target_link_libraries(fuzz_controller_node PRIVATE fz_controller)
  # The firmware's own shell on a host board (fuzz_firmware.cpp implements target/mcu/board.hpp).
  target_sources(fuzz_firmware PRIVATE ${RRR_ROOT}/target/mcu/firmware_main.cpp)
  set_source_files_properties(${RRR_ROOT}/target/mcu/firmware_main.cpp PROPERTIES
                              COMPILE_DEFINITIONS main=rrr_firmware_main)
  target_include_directories(fuzz_firmware PRIVATE ${RRR_ROOT}/target/mcu)
  target_link_libraries(fuzz_firmware PRIVATE fz_controller)
  target_link_libraries(fuzz_model_yaml PRIVATE fz_common)
  target_link_libraries(fuzz_vision_calibration PRIVATE fz_vision)
  # The camera file's acquisition map: the parser alone (no Aravis: it needs none of it).
  target_sources(fuzz_vision_calibration PRIVATE ${RRR_ROOT}/host/vision_aravis/src/acquisition_settings.cpp)
  target_link_libraries(fuzz_vision_calibration PRIVATE yaml-cpp)
  target_include_directories(fuzz_vision_calibration PRIVATE ${RRR_ROOT}/host/vision_aravis/include
                                                             ${RRR_ROOT}/host/vision/src)
  target_link_libraries(fuzz_measure_frame PRIVATE fz_vision)

  # The canary: proves that the ctest runner fails on a crash (its test is WILL_FAIL).
  add_executable(fuzz_canary fuzz_canary.cpp)
  target_link_options(fuzz_canary PRIVATE -fsanitize=fuzzer)
  return()
endif()

# ---- inside the project: probe clang, add the sub-build and the tests -------------------------
option(RRR_BUILD_FUZZ "Build the libFuzzer targets with clang and run each for a bounded time in ctest" ON)
# Parallel jobs of the sub-build: it runs as one job of the outer build, so 1 keeps the total at
# the outer -j.
set(RRR_FUZZ_JOBS 1 CACHE STRING "Parallel compile jobs of the fuzz sub-build")
set(RRR_FUZZ_SECONDS 10 CACHE STRING "Seconds each fuzz target runs under ctest")
if(NOT RRR_BUILD_FUZZ)
  message(WARNING "RRR_BUILD_FUZZ=OFF: the libFuzzer targets and their ctest rows (rrr_fuzz_*) are left out")
  return()
endif()
find_program(RRR_CLANGXX NAMES clang++-14 clang++)
find_program(RRR_CLANG NAMES clang-14 clang)
if(NOT RRR_CLANGXX OR NOT RRR_CLANG)
  message(FATAL_ERROR "fuzz: no clang/clang++ for the libFuzzer targets: install clang and libclang-rt-14-dev "
                      "(bash scripts/install-deps.sh), or configure with -DRRR_BUILD_FUZZ=OFF")
endif()
set(_probe_dir ${CMAKE_CURRENT_BINARY_DIR}/probe)
file(MAKE_DIRECTORY ${_probe_dir})
file(WRITE ${_probe_dir}/probe.cpp
     "#include <cstddef>\n#include <cstdint>\n"
     "extern \"C\" int LLVMFuzzerTestOneInput(const uint8_t*, size_t) { return 0; }\n")
execute_process(
  COMMAND ${RRR_CLANGXX} -fsanitize=fuzzer,address,undefined ${_probe_dir}/probe.cpp -o ${_probe_dir}/probe
  RESULT_VARIABLE _probe_rc OUTPUT_QUIET ERROR_QUIET)
if(NOT _probe_rc EQUAL 0)
  message(FATAL_ERROR "fuzz: ${RRR_CLANGXX} cannot link -fsanitize=fuzzer,address,undefined "
                      "(libclang-rt-14-dev missing? bash scripts/install-deps.sh installs it), or configure "
                      "with -DRRR_BUILD_FUZZ=OFF")
endif()
message(STATUS "fuzz: libFuzzer targets built with ${RRR_CLANGXX}")

# The sources of the libraries the fuzzers link, from the real targets (all defined by now:
# tests/ is added after target/, common/ and host/). Rewritten only when a list changes.
set(_lists "")
foreach(lib rrr_core rrr_wire rrr_shell rrr_common rrr_vision rrr_vision_kernels)
  get_target_property(_srcs ${lib} SOURCES)
  get_target_property(_dir ${lib} SOURCE_DIR)
  set(_abs "")
  foreach(src ${_srcs})
    if(IS_ABSOLUTE ${src})
      list(APPEND _abs ${src})
    else()
      list(APPEND _abs ${_dir}/${src})
    endif()
  endforeach()
  string(APPEND _lists "set(RRR_FUZZ_SOURCES_${lib} \"${_abs}\")\n")
endforeach()
set(_sources_file ${CMAKE_CURRENT_BINARY_DIR}/fuzz_sources.cmake)
file(WRITE ${_sources_file}.new "# Written by tests/fuzz/CMakeLists.txt from the real targets' SOURCES.\n${_lists}")
configure_file(${_sources_file}.new ${_sources_file} COPYONLY)

include(ExternalProject)
set(_fuzz_bin ${CMAKE_CURRENT_BINARY_DIR}/build)
ExternalProject_Add(rrr_fuzz
  SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}
  BINARY_DIR ${_fuzz_bin}
  CMAKE_ARGS -DCMAKE_CXX_COMPILER=${RRR_CLANGXX} -DCMAKE_C_COMPILER=${RRR_CLANG}
             -DCMAKE_BUILD_TYPE=RelWithDebInfo
             -DRRR_ROOT=${PROJECT_SOURCE_DIR}
             -DRRR_LCM_GEN_INCLUDE=${PROJECT_BINARY_DIR}/lcmtypes/include
             -DRRR_FUZZ_SOURCES_FILE=${_sources_file}
  BUILD_COMMAND ${CMAKE_COMMAND} --build ${_fuzz_bin} -j ${RRR_FUZZ_JOBS}
  BUILD_ALWAYS ON
  INSTALL_COMMAND ""
  DEPENDS rrr_lcmtypes_cpp
  USES_TERMINAL_BUILD ON)
set_property(GLOBAL PROPERTY RRR_FUZZ_BIN_DIR ${_fuzz_bin})

set(_runner ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzz.sh)
foreach(t ${RRR_FUZZ_TARGETS})
  add_test(NAME rrr_fuzz_${t}
    COMMAND bash ${_runner} ${_fuzz_bin}/${t} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${t}
            ${RRR_FUZZ_SECONDS} ${CMAKE_CURRENT_BINARY_DIR}/run/${t})
  set_tests_properties(rrr_fuzz_${t} PROPERTIES LABELS fuzz TIMEOUT 120 ENVIRONMENT RUN_FUZZ_SEED=1)
endforeach()
# The runner must be able to fail: the canary crashes on its seed.
add_test(NAME rrr_fuzz_runner_detects_crash
  COMMAND bash ${_runner} ${_fuzz_bin}/fuzz_canary ${CMAKE_CURRENT_SOURCE_DIR}/corpus/fuzz_canary
          5 ${CMAKE_CURRENT_BINARY_DIR}/run/fuzz_canary)
set_tests_properties(rrr_fuzz_runner_detects_crash PROPERTIES LABELS fuzz TIMEOUT 60 WILL_FAIL TRUE)
