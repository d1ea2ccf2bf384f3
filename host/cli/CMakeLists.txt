# `rrr`: the host command line. Each layer registers its own subcommands (commands.hpp).
add_library(rrr_cli_common STATIC cli_common.cpp)
target_include_directories(rrr_cli_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(rrr_cli_common PRIVATE RRR_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
rrr_strict(rrr_cli_common)

add_executable(rrr main.cpp cmd_kinematics.cpp)
target_link_libraries(rrr PRIVATE rrr_cli_common rrr::common CLI11::CLI11)
rrr_strict(rrr)

# Layers that add subcommands; each file is owned by its layer.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_core.cpp AND TARGET rrr::core)
  target_sources(rrr PRIVATE cmd_core.cpp)
  target_link_libraries(rrr PRIVATE rrr::core)
  target_compile_definitions(rrr PRIVATE RRR_HAVE_CORE_CLI)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_vision.cpp AND TARGET rrr::vision)
  target_sources(rrr PRIVATE cmd_vision.cpp)
  target_link_libraries(rrr PRIVATE rrr::vision)
  target_compile_definitions(rrr PRIVATE RRR_HAVE_VISION_CLI)
endif()
