# The drive check (rrr::drive_check): whatever answers on RRR_SERVO / RRR_ENCODER exercised against
# the drive contract of docs/drives.md. A node that records what it sends and reads, and the
# verdicts as a pure function of that record; `rrr drives check` is its command line.
add_library(rrr_drive_check src/drive_check.cpp src/evaluate.cpp)
add_library(rrr::drive_check ALIAS rrr_drive_check)
target_include_directories(rrr_drive_check PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rrr_drive_check PUBLIC rrr::runtime PRIVATE rrr::convert rrr::core)
rrr_strict(rrr_drive_check)
