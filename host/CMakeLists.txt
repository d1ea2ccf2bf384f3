# Host side: libraries and programs that run on the PC next to the stage.
# Each subfolder is one layer (docs/architecture.md), listed after the layers it links.
foreach(sub convert runtime vision vision_aravis camera_cli vision_service sim calibration controller system firmware_link bridge site doctor drive_check view cli apps tools)
  add_subdirectory(${sub})
endforeach()
