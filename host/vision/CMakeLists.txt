# Vision layer: LED marker measurement, planar pose, camera and stage calibration, and the
# synthetic camera that stands in for the real one in the simulator and the tests.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d)
find_package(hwy 1.0 REQUIRED CONFIG)

# The detector's per-pixel loops in vector code (Google Highway: every x86 or Arm instruction
# set compiled in, the CPU's best chosen at run time) beside their scalar references; raw
# pointers only, no OpenCV, so the library also builds alone for another architecture
# (tests/vision/aarch64).
add_library(rrr_vision_kernels STATIC src/scan_kernels.cpp)
add_library(rrr::vision_kernels ALIAS rrr_vision_kernels)
target_include_directories(rrr_vision_kernels PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(rrr_vision_kernels PUBLIC hwy::hwy)
set_source_files_properties(src/scan_kernels.cpp PROPERTIES COMPILE_OPTIONS "-O3")
rrr_strict(rrr_vision_kernels)

add_library(rrr_vision
  src/camera_model.cpp
  src/calibration_file.cpp
  src/renderer.cpp
  src/detector.cpp
  src/stage_calibration.cpp
  src/pose.cpp
  src/calibration.cpp
  src/frame_source.cpp
  src/photon_transfer.cpp
  src/online_gain.cpp
)
add_library(rrr::vision ALIAS rrr_vision)
target_include_directories(rrr_vision PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(rrr_vision SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(rrr_vision PRIVATE yaml-cpp rrr_vision_kernels)
target_link_libraries(rrr_vision PUBLIC rrr::common Eigen3::Eigen ${OpenCV_LIBS})
# The coarse scan and the centroid loops are the hot path of every frame; -O3 lets GCC
# vectorise them without changing the project's build type.
set_source_files_properties(src/detector.cpp src/renderer.cpp PROPERTIES COMPILE_OPTIONS "-O3")
rrr_strict(rrr_vision)
