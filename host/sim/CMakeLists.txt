# The simulated stage: drives, encoders and the true (flawed) mechanism (rrr::sim, links common/
# and the host's unit conversions), and the node that puts it on LCM (rrr::sim_node).
add_library(rrr_sim src/stage_plant.cpp src/drive_faults.cpp)
add_library(rrr::sim ALIAS rrr_sim)
target_include_directories(rrr_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rrr_sim PUBLIC rrr::common PRIVATE rrr::convert)
rrr_strict(rrr_sim)

# The simulated stage's truth as command-line options (rrr::sim_options): the one set that
# rrr-stage, rrr experiment and a calibration's --sim all take.
add_library(rrr_sim_options src/truth_options.cpp src/drive_fault_option.cpp)
add_library(rrr::sim_options ALIAS rrr_sim_options)
target_link_libraries(rrr_sim_options PUBLIC rrr::sim PRIVATE CLI11::CLI11)
rrr_strict(rrr_sim_options)

add_library(rrr_sim_node src/stage_node.cpp)
add_library(rrr::sim_node ALIAS rrr_sim_node)
target_link_libraries(rrr_sim_node PUBLIC rrr::sim rrr::runtime PRIVATE rrr::convert)
rrr_strict(rrr_sim_node)

# The simulator's camera: renders the scenes the stage publishes as frames for the vision
# service (a vision::FrameSource, like a real camera's driver).
add_library(rrr_sim_camera src/scene_camera.cpp)
add_library(rrr::sim_camera ALIAS rrr_sim_camera)
target_include_directories(rrr_sim_camera PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rrr_sim_camera PUBLIC rrr::vision rrr::runtime)
rrr_strict(rrr_sim_camera)
