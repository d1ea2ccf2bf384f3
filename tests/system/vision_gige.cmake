# rrr-vision as a process against a GigE Vision camera (ArvGvFakeCamera on lo, served by the
# test, showing the LED plate): poses within 1 um, and the camera stopped and started again,
# said on RRR_VISION_STATUS; and rrr measure taking its frames from the same camera. Inside a private network namespace of its own (in_netns.sh).
add_executable(rrr_test_vision_service_gv test_vision_service_gv.cpp)
target_link_libraries(rrr_test_vision_service_gv PRIVATE rrr_aravis_test_plate rrr::runtime rrr::lcmtypes
                                                         rrr::gtest_main)
target_compile_definitions(rrr_test_vision_service_gv PRIVATE RRR_VISION_BIN="$<TARGET_FILE:rrr-vision>"
                                                              RRR_BIN="$<TARGET_FILE:rrr>"
                                                              RRR_TEST_DIR="${CMAKE_CURRENT_BINARY_DIR}")
add_dependencies(rrr_test_vision_service_gv rrr-vision rrr)
rrr_strict(rrr_test_vision_service_gv)
foreach(t MeasuresTheCameraAndSaysWhenItIsLostAndBack MeasureCommandTakesItsFramesFromTheCamera
          TwelveBitCameraThroughTheCommandLine CalibrateStageTakesItsFramesFromCameras
          CalibrateCameraTakesItsBoardViewsFromTheCamera)
  add_test(NAME system.vision_gige.${t}
           COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh $<TARGET_FILE:rrr_test_vision_service_gv>
                   --gtest_filter=VisionServiceGv.${t})
  set_tests_properties(system.vision_gige.${t} PROPERTIES TIMEOUT 120 ${RRR_ALONE})
endforeach()
