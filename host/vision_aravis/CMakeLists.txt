# Industrial cameras through Aravis 0.8 (GigE Vision, USB3 Vision) as a vision::FrameSource.
# Its own layer so that host/vision, the simulator and the tests never need Aravis or glib.
find_package(PkgConfig REQUIRED)
# GLOBAL: the tests drive the fake cameras through Aravis directly.
pkg_check_modules(ARAVIS REQUIRED IMPORTED_TARGET GLOBAL aravis-0.8)
find_package(Threads REQUIRED)

add_library(rrr_vision_aravis
  src/aravis_source.cpp
  src/acquisition_settings.cpp
)
add_library(rrr::vision_aravis ALIAS rrr_vision_aravis)
target_include_directories(rrr_vision_aravis PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The `acquisition:` map lives in the camera calibration file: read with host/vision's own
# reader of those files (private to host/vision, hence the path), so both refuse alike.
target_include_directories(rrr_vision_aravis PRIVATE ${PROJECT_SOURCE_DIR}/host/vision/src)
target_link_libraries(rrr_vision_aravis PUBLIC rrr::vision PRIVATE PkgConfig::ARAVIS yaml-cpp Threads::Threads)
rrr_strict(rrr_vision_aravis)
