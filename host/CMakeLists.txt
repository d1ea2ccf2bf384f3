# Host side: libraries and programs that run on the PC next to the stage.
# Each subfolder is one layer; see docs/architecture.md.
foreach(sub convert runtime vision vision_aravis camera_cli vision_service sim calibration controller system firmware bridge cli apps tools)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
