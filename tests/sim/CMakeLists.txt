add_executable(rrr_test_sim test_stage_plant.cpp)
target_link_libraries(rrr_test_sim PRIVATE rrr::sim rrr::convert rrr::gtest_main)
rrr_strict(rrr_test_sim)
gtest_discover_tests(rrr_test_sim DISCOVERY_TIMEOUT 30)

add_executable(rrr_test_sim_camera test_scene_camera.cpp)
# With the vision service (VisionNode) too: the scene camera's frames measured by the service.
target_link_libraries(rrr_test_sim_camera PRIVATE rrr::sim_camera rrr::vision_node rrr::gtest_main)
rrr_strict(rrr_test_sim_camera)
gtest_discover_tests(rrr_test_sim_camera DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)

# The stage's truth: model file, seeded and scaled flaws, stiction, joint play, compliance, and
# the options that set them.
add_executable(rrr_test_sim_truth test_stage_flaws.cpp test_truth_options.cpp)
target_link_libraries(rrr_test_sim_truth PRIVATE rrr::sim_options rrr::convert CLI11::CLI11 rrr::gtest_main)
rrr_strict(rrr_test_sim_truth)
gtest_discover_tests(rrr_test_sim_truth DISCOVERY_TIMEOUT 30)
