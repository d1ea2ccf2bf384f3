# Runtime of the processes: typed inboxes, the node interface, lockstep and real clocks.
add_library(rrr_runtime src/lockstep.cpp src/realtime.cpp src/heartbeat.cpp)
add_library(rrr::runtime ALIAS rrr_runtime)
target_include_directories(rrr_runtime PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rrr_runtime PUBLIC rrr::lcmtypes rrr::core)
rrr_strict(rrr_runtime)
