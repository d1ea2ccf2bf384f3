# The fixed-point control core (issue 3): pure, allocation-free, no host dependencies.
# Buildable on its own (cmake -S target -B build-t), as part of the project, and cross-compiled
# for the Cortex-M4 with cmake/arm-none-eabi-cortex-m4.cmake (which also builds the MCU image).
cmake_minimum_required(VERSION 3.25)
if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(rrr_target LANGUAGES C CXX)
  set(CMAKE_CXX_STANDARD 20)
  set(CMAKE_CXX_STANDARD_REQUIRED ON)
  set(CMAKE_CXX_EXTENSIONS OFF)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
  endif()
endif()
include(${CMAKE_CURRENT_LIST_DIR}/../cmake/RrrWarnings.cmake)

add_library(rrr_core STATIC
  src/kinematics.cpp
  src/fuzzy.cpp
  src/pi.cpp
  src/profile.cpp
  src/controller.cpp
)
add_library(rrr::core ALIAS rrr_core)
target_include_directories(rrr_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_features(rrr_core PUBLIC cxx_std_20)
rrr_strict_core(rrr_core)

# Golden scenarios and the scripted plant: same sources on x86 and in the MCU image.
add_library(rrr_golden STATIC
  golden/builtin_models.cpp
  golden/scripted_plant.cpp
  golden/golden.cpp
)
add_library(rrr::golden ALIAS rrr_golden)
target_include_directories(rrr_golden PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/golden)
target_link_libraries(rrr_golden PUBLIC rrr_core)
rrr_strict_core(rrr_golden)

if(NOT CMAKE_CROSSCOMPILING)
  add_executable(rrr_golden_host golden/host_main.cpp)
  target_link_libraries(rrr_golden_host PRIVATE rrr_golden)
  rrr_strict(rrr_golden_host)
endif()
