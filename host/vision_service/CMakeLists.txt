# The vision service: host/vision's measurement behind an LCM shell, measuring the frames of
# any vision::FrameSource. It links the simulator's scene camera only for the constructor
# without a source that the in-process World still uses (see vision_node.hpp).
find_package(Threads REQUIRED)
add_library(rrr_vision_node src/vision_node.cpp src/preview.cpp)
add_library(rrr::vision_node ALIAS rrr_vision_node)
target_include_directories(rrr_vision_node PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rrr_vision_node PUBLIC rrr::vision rrr::runtime rrr::sim_camera PRIVATE rrr::convert Threads::Threads)
rrr_strict(rrr_vision_node)
