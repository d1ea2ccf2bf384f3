# Kinematic self-calibration (rrr::calibration): identification of the chain parameters from
# measured poses and encoder angles (Ceres, automatic derivatives), the choice of the poses, and
# the procedure that visits them through a stage it is given. Pure: links the shared kinematics
# only.
find_package(Ceres REQUIRED)

add_library(rrr_calibration
  src/first_move.cpp
  src/kinematic_identification.cpp
  src/pose_design.cpp
  src/procedure.cpp
)
add_library(rrr::calibration ALIAS rrr_calibration)
target_include_directories(rrr_calibration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rrr_calibration PUBLIC rrr::common Eigen3::Eigen PRIVATE Ceres::ceres)
rrr_strict(rrr_calibration)
