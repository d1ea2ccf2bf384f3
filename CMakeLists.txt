cmake_minimum_required(VERSION 3.25)
project(rrr_stage VERSION 0.1.0 LANGUAGES C CXX)

# Vision-guided 3-RRR positioning stage: fixed-point control core (target/), shared
# double-precision kinematics (common/), host tools and processes (host/), messages (lcmtypes/).

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(RrrWarnings)
include(RrrVersion)
rrr_git_version(RRR_VERSION)
message(STATUS "rrr version ${RRR_VERSION}")

option(RRR_BUILD_TESTS "Build the tests and benchmarks" ON)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(CLI11 REQUIRED)

enable_testing()

add_subdirectory(target)
add_subdirectory(common)
add_subdirectory(lcmtypes)
add_subdirectory(host)
if(RRR_BUILD_TESTS)
  add_subdirectory(tests)
endif()
include(RrrInstall)
include(RrrPackage)
