# The firmware as the system's controller: the node that carries the controller's LCM channels
# over a serial line to the Cortex-M4 image and back (rrr-serial-bridge, rrr-controller --firmware,
# the World's firmware option), and the serial line's OS side (tty, unix socket).
add_library(rrr_bridge src/bridge_node.cpp src/serial_port.cpp)
add_library(rrr::bridge ALIAS rrr_bridge)
target_include_directories(rrr_bridge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rrr_bridge PUBLIC rrr::controller_node rrr::runtime rrr::firmware_link)
rrr_strict(rrr_bridge)

# The line rates alone (rrr/bridge/baud_rates.hpp), for what checks a rate without opening a line.
add_library(rrr_bridge_baud_rates INTERFACE)
add_library(rrr::bridge_baud_rates ALIAS rrr_bridge_baud_rates)
target_include_directories(rrr_bridge_baud_rates INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
