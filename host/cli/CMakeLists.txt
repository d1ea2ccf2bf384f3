# `rrr`: the host command line. Each layer registers its own subcommands (commands.hpp).
add_library(rrr_cli_common STATIC cli_common.cpp)
target_include_directories(rrr_cli_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(rrr_cli_common PUBLIC rrr::records PRIVATE rrr::common)
rrr_strict(rrr_cli_common)

# Each cmd_*.cpp registers the subcommands of one layer (commands.hpp).
add_executable(rrr main.cpp cmd_kinematics.cpp cmd_core.cpp cmd_vision.cpp cmd_system.cpp cmd_calibrate_kinematics.cpp
                   cmd_site.cpp cmd_doctor.cpp cmd_drives.cpp)
target_link_libraries(rrr PRIVATE rrr::version rrr_cli_common rrr::common rrr::core rrr::convert rrr::vision rrr::camera_cli
                      rrr::system rrr::sim_options rrr::calibration rrr::site rrr::doctor rrr::drive_check CLI11::CLI11)
rrr_strict(rrr)
