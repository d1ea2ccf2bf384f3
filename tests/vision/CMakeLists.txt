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
