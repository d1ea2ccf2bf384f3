# The host's conversions from doubles to wire units and core formats (host/convert).
add_executable(rrr_test_host_convert test_convert.cpp)
target_link_libraries(rrr_test_host_convert PRIVATE rrr::convert rrr::gtest_main)
rrr_strict(rrr_test_host_convert)
gtest_discover_tests(rrr_test_host_convert DISCOVERY_TIMEOUT 30)

# Integration tests of the `rrr` command line: the real binary, run as a user would.
add_executable(rrr_test_cli test_cli_kinematics.cpp cli_runner.cpp)
target_sources(rrr_test_cli PRIVATE test_cli_move.cpp test_exit_codes.cpp)  # `rrr move` needs the system layer
target_sources(rrr_test_cli PRIVATE test_cli_truth.cpp)  # rrr experiment's stage truth options
target_sources(rrr_test_cli PRIVATE test_cli_correction_form.cpp)  # its simulation study switches
target_sources(rrr_test_cli PRIVATE test_cli_experiment_plots.cpp)  # its pictures, per model run
target_include_directories(rrr_test_cli PRIVATE ${PROJECT_SOURCE_DIR}/host/cli)  # exit_codes.hpp
target_link_libraries(rrr_test_cli PRIVATE rrr::lcmtypes)
target_link_libraries(rrr_test_cli PRIVATE rrr::gtest_main)
target_compile_definitions(rrr_test_cli PRIVATE RRR_BIN="$<TARGET_FILE:rrr>"
                                                RRR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(rrr_test_cli rrr)
rrr_strict(rrr_test_cli)
gtest_discover_tests(rrr_test_cli DISCOVERY_TIMEOUT 30)

# The plotting scripts' shebang is the Python rrr runs them with; its twin, a scratch copy of a
# script with another shebang, must fail.
add_test(NAME cli_plot_scripts_use_rrrs_python
         COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/plot_scripts_python.cmake)
set(twin ${CMAKE_CURRENT_BINARY_DIR}/plot_scripts_python_twin)
file(MAKE_DIRECTORY ${twin}/scripts ${twin}/host/cli)
file(COPY ${PROJECT_SOURCE_DIR}/host/cli/cli_common.cpp DESTINATION ${twin}/host/cli)
file(GLOB _plot_scripts ${PROJECT_SOURCE_DIR}/scripts/*.py)
file(COPY ${_plot_scripts} DESTINATION ${twin}/scripts)
file(WRITE ${twin}/scripts/plot_other.py "#!/usr/bin/env python3\n")
add_test(NAME cli_plot_scripts_use_rrrs_python_twin
         COMMAND ${CMAKE_COMMAND} -DSRC=${twin} -P ${CMAKE_CURRENT_SOURCE_DIR}/plot_scripts_python.cmake)
set_tests_properties(cli_plot_scripts_use_rrrs_python_twin PROPERTIES
                     PASS_REGULAR_EXPRESSION "-- plot_other\\.py: shebang '#!/usr/bin/env python3', expected")

# The processes refuse bad model and calibration files at start-up (exit non-zero, the file and
# the field named): rrr-controller, rrr-vision and the `rrr` commands that read these files.
add_executable(rrr_test_bad_files test_bad_files.cpp)
target_link_libraries(rrr_test_bad_files PRIVATE rrr::gtest_main)
target_compile_definitions(rrr_test_bad_files PRIVATE RRR_BIN="$<TARGET_FILE:rrr>"
                                                      RRR_CONTROLLER_BIN="$<TARGET_FILE:rrr-controller>"
                                                      RRR_VISION_BIN="$<TARGET_FILE:rrr-vision>")
add_dependencies(rrr_test_bad_files rrr rrr-controller rrr-vision)
rrr_strict(rrr_test_bad_files)
gtest_discover_tests(rrr_test_bad_files TEST_PREFIX bad_files. DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 180)

# The vision service's status message: a scripted source's counters, loss and return at once.
add_executable(rrr_test_vision_status test_vision_status.cpp)
target_link_libraries(rrr_test_vision_status PRIVATE rrr::vision_node rrr::gtest_main)
rrr_strict(rrr_test_vision_status)
gtest_discover_tests(rrr_test_vision_status DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)

# The vision service's running gain estimate: used once usable, a disagreeing camera file's gain
# reported, restarted by a change of the camera's gain setting.
add_executable(rrr_test_vision_gain test_vision_gain.cpp)
target_link_libraries(rrr_test_vision_gain PRIVATE rrr::vision_node rrr::gtest_main)
rrr_strict(rrr_test_vision_gain)
gtest_discover_tests(rrr_test_vision_gain DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)

# The vision preview for the operator's view: rate in lockstep, images that decode, crops about
# the markers, saturation, 16-bit crops, 0 Hz and rates out of range; rrr-vision refuses them too.
add_executable(rrr_test_vision_preview test_vision_preview.cpp)
target_link_libraries(rrr_test_vision_preview PRIVATE rrr::vision_node rrr::gtest_main)
rrr_strict(rrr_test_vision_preview)
gtest_discover_tests(rrr_test_vision_preview DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)
foreach(hz 31 -1 x)
  add_test(NAME vision_preview.cli_refuses_preview_hz_${hz} COMMAND rrr-vision --lcm-url memq:// --preview-hz ${hz} --duration 0.1)
  set_tests_properties(vision_preview.cli_refuses_preview_hz_${hz} PROPERTIES
                       PASS_REGULAR_EXPRESSION "rrr-vision: error: --preview-hz: " TIMEOUT 10)
endforeach()

# The host's procedures without a process spawned: the move client's rules and the controller
# commands in lockstep (the simulated world, a controller alone, nothing), and the
# self-calibration procedure on the simulated world.
add_executable(rrr_test_host_procedures test_move_client.cpp test_calibration_procedure.cpp)
target_link_libraries(rrr_test_host_procedures PRIVATE rrr::system rrr::calibration rrr::sim_options
                                                       rrr::convert rrr::gtest_main)
rrr_strict(rrr_test_host_procedures)
gtest_discover_tests(rrr_test_host_procedures DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 300)

# The heartbeat every process sends on RRR_PROCESS (rrr/runtime/heartbeat.hpp).
add_executable(rrr_test_heartbeat test_heartbeat.cpp)
target_link_libraries(rrr_test_heartbeat PRIVATE rrr::runtime rrr::version rrr::gtest_main)
rrr_strict(rrr_test_heartbeat)
gtest_discover_tests(rrr_test_heartbeat DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 60)

# Every program's --version gives the one version of the build (cmake/RrrVersion.cmake).
add_test(NAME versions_agree
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_versions.sh "${RRR_VERSION}"
          $<TARGET_FILE:rrr> $<TARGET_FILE:rrr-vision> $<TARGET_FILE:rrr-controller>
          $<TARGET_FILE:rrr-serial-bridge> $<TARGET_FILE:rrr-stage> $<TARGET_FILE:rrr-stall-probe>
          $<TARGET_FILE:rrr-boot-record>)
set_tests_properties(versions_agree PROPERTIES TIMEOUT 30)
