# `rrr doctor`: the checks of a lab PC running the stage. The judgments (checks.cpp) are pure;
# the probes read the machine, the bus, the camera (Aravis) and the serial line.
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
target_link_libraries(rrr_doctor PRIVATE rrr_app_common rrr::runtime rrr::core rrr::bridge
                                         rrr::firmware_link rrr::vision rrr::vision_aravis rrr::common
                                         PkgConfig::ARAVIS)
rrr_strict(rrr_doctor)
# The shared version (contract 1), once it is in the tree; until then the project's.
if(TARGET rrr::version)
  target_link_libraries(rrr_doctor PRIVATE rrr::version)
else()
  target_compile_definitions(rrr_doctor PRIVATE RRR_DOCTOR_PROJECT_VERSION="${PROJECT_VERSION}")
endif()
