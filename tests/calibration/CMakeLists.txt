add_executable(rrr_test_calibration test_kinematic_identification.cpp test_drift_reidentification.cpp)
target_link_libraries(rrr_test_calibration PRIVATE rrr::calibration rrr::gtest_main)
rrr_strict(rrr_test_calibration)
gtest_discover_tests(rrr_test_calibration DISCOVERY_TIMEOUT 30)

add_executable(rrr_bench_calibration bench_kinematic_identification.cpp)
target_link_libraries(rrr_bench_calibration PRIVATE rrr::calibration benchmark::benchmark)
rrr_strict(rrr_bench_calibration)

# The `rrr calibrate kinematics --sim` subcommand (runner shared with tests/host).
add_executable(rrr_test_cli_calibrate_kinematics test_cli_calibrate_kinematics.cpp ../host/cli_runner.cpp)
target_include_directories(rrr_test_cli_calibrate_kinematics PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../host)
target_link_libraries(rrr_test_cli_calibrate_kinematics PRIVATE rrr::calibration rrr::sim_options rrr::gtest_main)
target_compile_definitions(rrr_test_cli_calibrate_kinematics PRIVATE RRR_BIN="$<TARGET_FILE:rrr>"
                                                                     RRR_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(rrr_test_cli_calibrate_kinematics rrr)
rrr_strict(rrr_test_cli_calibrate_kinematics)
gtest_discover_tests(rrr_test_cli_calibrate_kinematics DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)

# The short version of scripts/calibration-sweep.sh (the full one: all start models, default and
# ten-times flaws, three seeds): default flaws, seeds 2 and 3, from theoretical and modified-3,
# each identified model then run through the experiment. About 30 s.
add_test(NAME calibration.sweep_short_default_flaws
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/check_calibration_sweep.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE:rrr>)
set_tests_properties(calibration.sweep_short_default_flaws PROPERTIES TIMEOUT 300 COST 30)
# Ten times the flaws (40 urad of play in each drive): seed 1 from theoretical and seed 3 from
# modified-1, the two worst runs before the play was identified and compensated. About 30 s.
add_test(NAME calibration.sweep_short_ten_times_flaws
         COMMAND ${CMAKE_COMMAND} -E env SCALES=10 "SEEDS=1 3" "MODELS=theoretical modified-1"
                 ${CMAKE_CURRENT_SOURCE_DIR}/check_calibration_sweep.sh ${PROJECT_SOURCE_DIR} $<TARGET_FILE:rrr>)
set_tests_properties(calibration.sweep_short_ten_times_flaws PROPERTIES TIMEOUT 300 COST 30)
