# Atomic records: a run of `rrr experiment` killed part-way leaves the previous results
# byte-identical and itself marked unfinished; the plotting scripts replace their pictures
# whole (a failure or a kill inside savefig leaves the earlier ones); the demo killed during
# its live part keeps the previous logs. Scripts in atomic/, no network but the demo's, which
# runs in a private namespace (in_netns.sh).
set(atomic_dir ${CMAKE_CURRENT_SOURCE_DIR}/atomic)
add_test(NAME atomic.experiment_killed_keeps_previous_results
         COMMAND ${atomic_dir}/test_experiment_atomic.sh $<TARGET_FILE:rrr>)
add_test(NAME atomic.plot_scripts_replace_figures_whole
         COMMAND ${atomic_dir}/test_plot_atomic.sh ${PROJECT_SOURCE_DIR}/scripts)
set_tests_properties(atomic.experiment_killed_keeps_previous_results PROPERTIES TIMEOUT 120 ${RRR_ALONE})
set_tests_properties(atomic.plot_scripts_replace_figures_whole PROPERTIES TIMEOUT 120)
add_test(NAME atomic.demo_killed_keeps_previous_logs
         COMMAND ${atomic_dir}/test_demo_atomic.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
# The demo's processes are pinned to both cores.
set_tests_properties(atomic.demo_killed_keeps_previous_logs PROPERTIES TIMEOUT 120 ${RRR_ALONE})
