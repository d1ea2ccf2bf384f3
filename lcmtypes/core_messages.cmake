# The control core's messages, generated from the .lcm files of this folder (gen_core_messages.py):
# the fixed-size structs of rrr/core/messages.hpp and the codec's field lists. Included by every
# build that compiles the core (target/CMakeLists.txt, for x86 and for each Cortex-M4 sub-build,
# and the fuzz sub-build), so each generates its own copy in its build tree and none needs lcm-gen.
# Defines the interface library rrr::core_messages (the generated include folder; linking it
# orders the generation before the compile).
include_guard(GLOBAL)

# The LCM types the core decodes or sends: one struct each in rrr::core::msg.
set(RRR_CORE_MESSAGE_TYPES
  encoder_feedback_t
  pose_measurement_t
  move_request_t
  control_model_t
  servo_setpoint_t
  controller_status_t
  sim_tick_t
  sim_ack_t
)

# Debian's python3 (standard library only); a cross build finds the build machine's.
find_program(RRR_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)

set(_rrr_msg_gen ${CMAKE_CURRENT_LIST_DIR}/gen_core_messages.py)
set(_rrr_msg_lcm)
foreach(type ${RRR_CORE_MESSAGE_TYPES})
  list(APPEND _rrr_msg_lcm ${CMAKE_CURRENT_LIST_DIR}/${type}.lcm)
endforeach()
set(_rrr_msg_dir ${CMAKE_CURRENT_BINARY_DIR}/generated/include)
set(_rrr_msg_out ${_rrr_msg_dir}/rrr/core/messages_generated.hpp
                 ${_rrr_msg_dir}/rrr/wire/lcm_fields_generated.hpp)
add_custom_command(
  OUTPUT ${_rrr_msg_out}
  COMMAND ${RRR_PYTHON3} ${_rrr_msg_gen} --out ${_rrr_msg_dir} ${_rrr_msg_lcm}
  DEPENDS ${_rrr_msg_gen} ${_rrr_msg_lcm}
  COMMENT "gen_core_messages.py: the core's message structs and the codec's field lists"
  VERBATIM)
add_custom_target(rrr_core_messages_gen DEPENDS ${_rrr_msg_out})

add_library(rrr_core_messages INTERFACE)
add_library(rrr::core_messages ALIAS rrr_core_messages)
target_include_directories(rrr_core_messages INTERFACE ${_rrr_msg_dir})
add_dependencies(rrr_core_messages rrr_core_messages_gen)
