# The system as it is deployed: `rrr move`'s exit status against the three real processes, and
# the controller on one host with the drives, the camera and the host tool on another (two
# network namespaces joined by a veth pair, inside a private one). Each runs alone (RUN_SERIAL):
# the processes are pinned to the two cores.
add_test(NAME system.move_exit_status
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh ${CMAKE_CURRENT_SOURCE_DIR}/test_move_exit_status.sh
                 $<TARGET_FILE_DIR:rrr-stage> $<TARGET_FILE:rrr>)
# About 12 s: five moves of at most 2.5 s each and the processes' start-up.
set_tests_properties(system.move_exit_status PROPERTIES TIMEOUT 120 ${RRR_ALONE})

# Each process's one ready line on stdout (channels, model or source, clock, real-time settings),
# started as a person starts it, with the default udpm URL inside the test's namespace.
add_test(NAME system.ready_lines
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh ${CMAKE_CURRENT_SOURCE_DIR}/test_ready_lines.sh
                 $<TARGET_FILE_DIR:rrr-stage>)
# About 5 s: four processes for 1 s each; RUN_SERIAL, as the controller takes CPU 0 at SCHED_FIFO.
set_tests_properties(system.ready_lines PROPERTIES TIMEOUT 60 ${RRR_ALONE})

# Two hosts: the recorder listens on the drives' side of the link.
add_executable(rrr_link_latency_recorder link_latency_recorder.cpp)
target_link_libraries(rrr_link_latency_recorder PRIVATE rrr::runtime rrr::lcmtypes CLI11::CLI11)
rrr_strict(rrr_link_latency_recorder)
add_test(NAME system.two_hosts_veth_moves_and_latency
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh ${CMAKE_CURRENT_SOURCE_DIR}/test_two_hosts.sh
                 $<TARGET_FILE_DIR:rrr-stage> $<TARGET_FILE:rrr> $<TARGET_FILE:rrr_link_latency_recorder>)
# About 15 s: four moves of about 2 s and the set-up; the time-out leaves room for a loaded machine.
set_tests_properties(system.two_hosts_veth_moves_and_latency PROPERTIES TIMEOUT 180 ${RRR_ALONE})

# Self-calibration through the three running processes (rrr calibrate kinematics without --sim,
# --send), then first moves with the model the controller was given.
add_test(NAME system.calibrate_kinematics_live
         COMMAND ${PROJECT_SOURCE_DIR}/scripts/in_netns.sh ${CMAKE_CURRENT_SOURCE_DIR}/test_calibrate_live.sh
                 $<TARGET_FILE_DIR:rrr-stage> $<TARGET_FILE:rrr>)
# About 40 s: 13 moves of about 2 s with 0.3 s of frames each, three moves after, the start-up.
set_tests_properties(system.calibrate_kinematics_live PROPERTIES TIMEOUT 240 ${RRR_ALONE})
