# Tests of host/vision: the synthetic camera, detection, pose, calibration, bad frames.
add_executable(rrr_test_vision
  test_camera_model.cpp
  test_renderer.cpp
  test_pose_accuracy.cpp
  test_bad_frames.cpp
  test_calibration.cpp
  test_frame_source.cpp
  test_calibration_files.cpp
  test_photon_transfer.cpp
  test_online_gain.cpp
)
target_link_libraries(rrr_test_vision PRIVATE rrr::vision rrr::common rrr::gtest_main)
# The calibration-file tests also replay the fuzz target's seeds (regressions included).
target_compile_definitions(rrr_test_vision PRIVATE
  RRR_FUZZ_CALIBRATION_CORPUS="${PROJECT_SOURCE_DIR}/tests/fuzz/corpus/fuzz_vision_calibration")
rrr_strict(rrr_test_vision)
gtest_discover_tests(rrr_test_vision DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# The detector's no-allocation-per-frame promise, counted by a replaced operator new
# (alloc_counter.hpp, shared with the camera source's test): its own binary, so the replacement
# sees nothing else.
add_library(rrr_test_alloc_counter STATIC alloc_counter.cpp)
target_include_directories(rrr_test_alloc_counter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
rrr_strict(rrr_test_alloc_counter)
add_executable(rrr_test_vision_alloc test_detector_alloc.cpp test_online_gain_alloc.cpp)
target_link_libraries(rrr_test_vision_alloc PRIVATE rrr::vision rrr_test_alloc_counter rrr::gtest_main)
rrr_strict(rrr_test_vision_alloc)
gtest_discover_tests(rrr_test_vision_alloc DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

# Frames of LEDs made without the project's renderer (its own pixels, Poisson and read noise).
add_library(rrr_test_independent_frames STATIC independent_frames.cpp)
target_include_directories(rrr_test_independent_frames PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rrr_test_independent_frames PUBLIC rrr::vision)
rrr_strict(rrr_test_independent_frames)

# The detector's vector code against its scalar reference, and against the figures the detector
# gave before it had vector code.
add_executable(rrr_test_scan_kernels test_scan_kernels.cpp test_detector_vector.cpp)
target_include_directories(rrr_test_scan_kernels PRIVATE ${PROJECT_SOURCE_DIR}/host/vision/src)
target_link_libraries(rrr_test_scan_kernels PRIVATE rrr::vision rrr_vision_kernels rrr_test_independent_frames
                      rrr::gtest_main)
target_compile_definitions(rrr_test_scan_kernels PRIVATE
  RRR_DETECTOR_GOLDEN="${CMAKE_CURRENT_SOURCE_DIR}/golden/detector_before_highway.txt")
rrr_strict(rrr_test_scan_kernels)
gtest_discover_tests(rrr_test_scan_kernels TEST_PREFIX vision. DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

add_executable(rrr_bench_vision bench_vision.cpp)
target_link_libraries(rrr_bench_vision PRIVATE rrr::vision rrr::vision_node rrr_test_independent_frames benchmark::benchmark)
set_source_files_properties(bench_vision.cpp PROPERTIES COMPILE_OPTIONS "-O3")
rrr_strict(rrr_bench_vision)

# The command line end to end (render -> files -> measure -> CSV).
add_test(NAME vision_cli_render_measure
         COMMAND ${CMAKE_COMMAND} -DRRR=$<TARGET_FILE:rrr> -DDIR=${CMAKE_CURRENT_BINARY_DIR}/cli_render_measure
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_render_measure.cmake)
set_tests_properties(vision_cli_render_measure PROPERTIES TIMEOUT 60)
# The running gain estimate over recorded still frames: usable, printed, a camera file's gain
# 30 % off said to disagree, none without need or with --no-estimate-gain.
add_test(NAME vision_cli_measure_gain
         COMMAND ${CMAKE_COMMAND} -DRRR=$<TARGET_FILE:rrr> -DDIR=${CMAKE_CURRENT_BINARY_DIR}/cli_measure_gain
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_measure_gain.cmake)
set_tests_properties(vision_cli_measure_gain PROPERTIES TIMEOUT 120)
# 12-bit frames through `rrr calibrate stage` (gain measured from the home frames) and measure.
add_test(NAME vision_cli_calibrate_stage_12bit
         COMMAND ${CMAKE_COMMAND} -DRRR=$<TARGET_FILE:rrr> -DDIR=${CMAKE_CURRENT_BINARY_DIR}/cli_calibrate_stage_12bit
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_calibrate_stage_12bit.cmake)
set_tests_properties(vision_cli_calibrate_stage_12bit PROPERTIES TIMEOUT 180)
# rrr calibrate camera: no OpenCV log lines, a missing view named, a view of another size named.
add_test(NAME vision_cli_calibrate_camera
         COMMAND ${CMAKE_COMMAND} -DRRR=$<TARGET_FILE:rrr> -DDIR=${CMAKE_CURRENT_BINARY_DIR}/cli_calibrate_camera
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/cli_calibrate_camera.cmake)
set_tests_properties(vision_cli_calibrate_camera PROPERTIES TIMEOUT 120)

# The kernels and their agreement test (test_scan_kernels.cpp) cross-compiled for aarch64
# (tests/vision/aarch64, cmake/aarch64-linux-gnu.cmake) and run under qemu-user, once per
# Highway target on aarch64 and per vector length; docs/vision.md, "On Arm hosts". The build row
# is the others' fixture; without the cross compiler or qemu it fails, and so do they.
option(RRR_TEST_AARCH64 "Cross-compile the vision kernels for aarch64 and test them under qemu-user" ON)
if(RRR_TEST_AARCH64)
  set(_a64 ${CMAKE_CURRENT_SOURCE_DIR}/aarch64/run.sh)
  set(_a64_dir ${CMAKE_CURRENT_BINARY_DIR}/aarch64)
  set(_a64_launcher "")
  if(CMAKE_CXX_COMPILER_LAUNCHER)
    list(GET CMAKE_CXX_COMPILER_LAUNCHER 0 _a64_launcher)  # ccache, if the host build has it
  endif()
  add_test(NAME vision.aarch64_kernels.build
           COMMAND bash ${_a64} build ${PROJECT_SOURCE_DIR} ${_a64_dir} ${_a64_launcher})
  set_tests_properties(vision.aarch64_kernels.build PROPERTIES TIMEOUT 300 FIXTURES_SETUP rrr_aarch64_kernels)
  # row name, mode, binary (tests/vision/aarch64/CMakeLists.txt), qemu -cpu, target, doubles per
  # vector. qemu-user's SVE length is 512 bits unless sve-default-vector-length (bytes) says more.
  set(_a64_rows
    "neon.cortex_a76|run|neon|cortex-a76|NEON|2"
    "sve.vl128|run|sve|max,sve128=on|SVE|2"
    "sve.vl256|run|sve|max,sve256=on|SVE|4"
    "sve.a64fx_vl512|run|sve|a64fx|SVE|8"
    "sve.vl1024|run|sve|max,sve-default-vector-length=128|SVE|16"
    "sve.vl2048|run|sve|max,sve-default-vector-length=256|SVE|32"
    "sve2.vl128|run|sve2|max,sve128=on|SVE2|2"
    "sve2.vl2048|run|sve2|max,sve-default-vector-length=256|SVE2|32"
    "sve_256.vl256|run|sve_256|max,sve256=on|SVE_256|4"
    "sve2_128.vl128|run|sve2_128|max,sve128=on|SVE2_128|2"
    "neon_twin_fails.cortex_a76|twin|neon_twin|cortex-a76|NEON|2"
    "sve_twin_fails.vl256|twin|sve_twin|max,sve256=on|SVE|4")
  foreach(_row ${_a64_rows})
    string(REPLACE "|" ";" _f "${_row}")
    list(GET _f 0 _name)
    list(GET _f 1 _mode)
    list(SUBLIST _f 2 4 _args)
    add_test(NAME vision.aarch64_kernels.${_name} COMMAND bash ${_a64} ${_mode} ${_a64_dir} ${_args})
    set_tests_properties(vision.aarch64_kernels.${_name} PROPERTIES TIMEOUT 60
                         FIXTURES_REQUIRED rrr_aarch64_kernels)
  endforeach()
else()
  message(WARNING "RRR_TEST_AARCH64=OFF: the vision kernels are not built or tested for aarch64")
endif()
