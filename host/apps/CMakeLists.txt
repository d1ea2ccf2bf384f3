# The processes of the running system. Each is a thin main around one node.
add_executable(rrr-stage rrr_stage_main.cpp)
target_link_libraries(rrr-stage PRIVATE rrr::version rrr::sim_node rrr::sim_options rrr::site CLI11::CLI11)
rrr_strict(rrr-stage)

add_executable(rrr-controller rrr_controller_main.cpp)
target_link_libraries(rrr-controller PRIVATE rrr::version rrr::controller_node rrr::bridge rrr::common rrr::convert rrr::site CLI11::CLI11)
rrr_strict(rrr-controller)

# The controller firmware on a serial line (a board's tty, a QEMU socket, or QEMU started here).
add_executable(rrr-serial-bridge rrr_serial_bridge_main.cpp)
target_link_libraries(rrr-serial-bridge PRIVATE rrr::version rrr::bridge rrr::common rrr::site CLI11::CLI11)
rrr_strict(rrr-serial-bridge)

add_executable(rrr-vision rrr_vision_main.cpp)
target_link_libraries(rrr-vision PRIVATE rrr::version rrr_vision_node rrr::camera_cli rrr::site CLI11::CLI11)
rrr_strict(rrr-vision)

# What the processes share (app_common.hpp), header only: the real-time defaults among it, which
# the systemd units' test and `rrr doctor` compare against.
add_library(rrr_app_common INTERFACE)
target_include_directories(rrr_app_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rrr_app_common INTERFACE rrr::runtime rrr::common rrr::site rrr::version CLI11::CLI11)

# The operator's view: the page, the live feed and the move form (host/view).
add_executable(rrr-view rrr_view_main.cpp)
target_link_libraries(rrr-view PRIVATE rrr::version rrr::view rrr_app_common rrr::site CLI11::CLI11)
rrr_strict(rrr-view)
