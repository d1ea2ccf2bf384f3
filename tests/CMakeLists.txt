# Tests mirror the source tree: tests/common for common/, tests/target for target/, and so on.
# Benchmarks (Google Benchmark) sit beside the tests of what they measure, as rrr_bench_* targets.
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
include(GoogleTest)

# GoogleTest's main, but a run that selects no test fails (tests/support/gtest_main.cpp): every
# test binary links this instead of GTest::gtest_main.
add_library(rrr_gtest_main STATIC support/gtest_main.cpp)
add_library(rrr::gtest_main ALIAS rrr_gtest_main)
target_link_libraries(rrr_gtest_main PUBLIC GTest::gtest)

# A row that must run alone (the real clock, processes pinned to both cores): RUN_SERIAL, and a
# high COST so that ctest starts all of them first, one after the other, instead of emptying both
# slots before each; the rows that share the machine then fill both cores. Use
# set_tests_properties(NAME PROPERTIES ${RRR_ALONE} ...).
set(RRR_ALONE ${RRR_ALONE} COST 10000)

foreach(sub common target firmware vision aravis sim calibration host site controller system packaging doctor drives view fuzz)
  add_subdirectory(${sub})
endforeach()

# Every relative link in README.md and docs/ resolves (tests/docs_links.py); its twin runs the
# check on a scratch tree with one broken link and must see it fail.
# Debian's python3, the one `rrr` runs its plotting scripts with (host/cli/cli_common.cpp).
find_program(RRR_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
add_test(NAME docs_relative_links_resolve
         COMMAND ${RRR_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/docs_links.py ${PROJECT_SOURCE_DIR})
add_test(NAME docs_links_check_detects_a_broken_link
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/docs_links_twin.sh ${RRR_PYTHON3}
                 ${CMAKE_CURRENT_SOURCE_DIR}/docs_links.py)
