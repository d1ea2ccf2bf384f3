# Tools beside the running system: the stall monitor (machine_stats: the kernel's figures on
# steal, faults and run delay; stall_monitor: wake-up latency threads and a sampler) and
# rrr-stall-probe, the command line around it. Nothing of the system links it but its tests.
add_library(rrr_stall_monitor src/machine_stats.cpp src/stall_monitor.cpp)
add_library(rrr::stall_monitor ALIAS rrr_stall_monitor)
target_include_directories(rrr_stall_monitor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
find_package(Threads REQUIRED)
target_link_libraries(rrr_stall_monitor PUBLIC Threads::Threads)
# The kernel's build configuration is often only in /proc/config.gz.
find_package(ZLIB REQUIRED)
target_link_libraries(rrr_stall_monitor PRIVATE ZLIB::ZLIB)
rrr_strict(rrr_stall_monitor)

add_executable(rrr-stall-probe rrr_stall_probe_main.cpp)
target_link_libraries(rrr-stall-probe PRIVATE rrr::stall_monitor rrr::version CLI11::CLI11)
rrr_strict(rrr-stall-probe)
