# The fixed-point control core (see issue "controller core"): pure, allocation-free, no host
# dependencies. Buildable on its own: cmake -S target -B build-target.
cmake_minimum_required(VERSION 3.25)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(rrr_target LANGUAGES C CXX)
endif()
