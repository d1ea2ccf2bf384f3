# The command-line face of a camera source (aravis:ID and the acquisition options), shared by
# `rrr` and `rrr-vision`.
add_library(rrr_camera_cli STATIC camera_options.cpp)
add_library(rrr::camera_cli ALIAS rrr_camera_cli)
target_include_directories(rrr_camera_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rrr_camera_cli PUBLIC rrr::vision_aravis CLI11::CLI11)
rrr_strict(rrr_camera_cli)
