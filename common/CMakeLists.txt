# The version (rrr/version.hpp): its own small library, so that a new commit rebuilds one file.
configure_file(src/version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)
add_library(rrr_version ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
add_library(rrr::version ALIAS rrr_version)
target_include_directories(rrr_version PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
rrr_strict(rrr_version)

# Shared double-precision kinematics of the stage: the reference every other layer trusts.
add_library(rrr_common
  src/stage_model.cpp
  src/install_paths.cpp
  src/kinematics.cpp
  src/workspace.cpp
)
add_library(rrr::common ALIAS rrr_common)
target_include_directories(rrr_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The core's bounds (the singularity bound) are the reference's too: one value, held by the core.
target_link_libraries(rrr_common PUBLIC Eigen3::Eigen rrr::core PRIVATE yaml-cpp)
rrr_strict(rrr_common)
