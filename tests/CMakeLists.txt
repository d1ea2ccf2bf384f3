# Tests mirror the source tree: tests/common for common/, tests/target for target/, and so on.
# Benchmarks (Google Benchmark) sit beside the tests of what they measure, as rrr_bench_* targets.
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
include(GoogleTest)

foreach(sub common target firmware vision aravis sim calibration host controller system fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${sub}/CMakeLists.txt)
    add_subdirectory(${sub})
  endif()
endforeach()
