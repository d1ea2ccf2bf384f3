# The system as a whole: the host's side of a move (the move client and the truth recorder, the
# model upload and the stop request, the wall-clock loop that runs them), the in-process world,
# the paper's experiment and the robustness map built on them, and the calibration's stage.
add_library(rrr_system src/move_client.cpp src/truth_recorder.cpp src/move_driver.cpp src/controller_commands.cpp
                       src/live_move.cpp src/world.cpp src/experiment.cpp src/robustness.cpp
                       src/calibration_stage.cpp src/status_words.cpp)
add_library(rrr::system ALIAS rrr_system)
target_include_directories(rrr_system PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rrr_system PUBLIC rrr::controller_node rrr::bridge rrr::sim_node rrr::vision_node rrr::common
                      rrr::calibration
                      PRIVATE rrr::convert)
rrr_strict(rrr_system)

# The records and how they are kept whole (atomic files, the experiment's run directory): no
# dependency but the standard library, so the command line's other subcommands use it too.
add_library(rrr_records src/records.cpp)
add_library(rrr::records ALIAS rrr_records)
target_include_directories(rrr_records PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
rrr_strict(rrr_records)
