# Another project's program built against an installed rrr (find_package(rrr CONFIG)): the
# fixed-point core's inverse kinematics beside the shared double-precision reference, on a model
# file from the installed data folder.
cmake_minimum_required(VERSION 3.25)
project(rrr_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(rrr 0.1 CONFIG REQUIRED)
message(STATUS "rrr ${rrr_VERSION} from ${rrr_DIR}, data ${rrr_DATA_DIR}")
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE rrr::core rrr::common rrr::version rrr::runtime)
target_compile_definitions(consumer PRIVATE RRR_CONSUMER_MODEL="${rrr_DATA_DIR}/models/theoretical.yaml")
