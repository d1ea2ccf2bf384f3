# Tests of host/vision: the synthetic camera, detection, pose, calibration, bad frames.
add_executable(rrr_test_vision
  test_camera_model.cpp
  test_renderer.cpp
  test_pose_accuracy.cpp
  test_bad_frames.cpp
  test_calibration.cpp
  test_frame_source.cpp
)
target_link_libraries(rrr_test_vision PRIVATE rrr::vision rrr::common GTest::gtest_main)
rrr_strict(rrr_test_vision)
gtest_discover_tests(rrr_test_vision DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 120)

add_executable(rrr_bench_vision bench_vision.cpp)
target_link_libraries(rrr_bench_vision PRIVATE rrr::vision benchmark::benchmark)
set_source_files_properties(bench_vision.cpp PROPERTIES COMPILE_OPTIONS "-O3")
rrr_strict(rrr_bench_vision)
