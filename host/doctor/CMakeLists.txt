# `rrr doctor`: the checks of a lab PC running the stage. The judgments (checks.cpp) are pure;
# the probes read the site's files, the machine, the bus (each process's heartbeat and status),
# the camera (Aravis) and the serial line.
add_library(rrr_doctor
  src/checks.cpp
  src/doctor.cpp
  src/files.cpp
  src/machine.cpp
  src/bus.cpp
  src/devices.cpp
)
add_library(rrr::doctor ALIAS rrr_doctor)
target_include_directories(rrr_doctor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rrr_doctor PUBLIC rrr::site
                                  PRIVATE rrr_app_common rrr::runtime rrr::core rrr::bridge rrr::firmware_link
                                          rrr::vision rrr::vision_aravis rrr::common rrr::version rrr::lcmtypes rrr::system
                                          PkgConfig::ARAVIS)
rrr_strict(rrr_doctor)
