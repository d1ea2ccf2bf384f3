# LCM message types, one .lcm file per type, package `rrr_msgs`. The build generates C++ headers
# (interface library rrr::lcmtypes) and a Java jar of the same types (rrr_msgs.jar) so that
# lcm-spy and the log-decoding test see every channel.
file(GLOB RRR_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
list(SORT RRR_LCM_FILES)

find_program(LCM_GEN lcm-gen REQUIRED)
# Debian's lcm.pc requires glib's .pc files; the library and header are all we link against.
find_library(LCM_LIBRARY lcm REQUIRED)
find_path(LCM_INCLUDE_DIR lcm/lcm-cpp.hpp REQUIRED)

set(gen_cpp ${CMAKE_CURRENT_BINARY_DIR}/include)
set(gen_java ${CMAKE_CURRENT_BINARY_DIR}/java)
set(cpp_headers)
set(java_sources)
foreach(f ${RRR_LCM_FILES})
  get_filename_component(type ${f} NAME_WE)
  list(APPEND cpp_headers ${gen_cpp}/rrr_msgs/${type}.hpp)
  list(APPEND java_sources ${gen_java}/rrr_msgs/${type}.java)
endforeach()

add_custom_command(
  OUTPUT ${cpp_headers}
  COMMAND ${LCM_GEN} --cpp --cpp-std c++11 --cpp-hpath ${gen_cpp} ${RRR_LCM_FILES}
  DEPENDS ${RRR_LCM_FILES}
  COMMENT "lcm-gen: C++ message headers"
  VERBATIM)
add_custom_target(rrr_lcmtypes_cpp DEPENDS ${cpp_headers})

add_library(rrr_lcmtypes INTERFACE)
add_library(rrr::lcmtypes ALIAS rrr_lcmtypes)
add_dependencies(rrr_lcmtypes rrr_lcmtypes_cpp)
target_include_directories(rrr_lcmtypes SYSTEM INTERFACE ${gen_cpp})
target_include_directories(rrr_lcmtypes SYSTEM INTERFACE ${LCM_INCLUDE_DIR})
target_link_libraries(rrr_lcmtypes INTERFACE ${LCM_LIBRARY})

# Java jar for lcm-spy and the log-decoding test: lcm-spy must see every channel.
find_package(Java COMPONENTS Development REQUIRED)
find_file(LCM_JAR lcm.jar PATHS /usr/share/java /usr/local/share/java REQUIRED)
set(RRR_LCM_JAR ${CMAKE_CURRENT_BINARY_DIR}/rrr_msgs.jar CACHE INTERNAL "")
add_custom_command(
  OUTPUT ${RRR_LCM_JAR}
  COMMAND ${CMAKE_COMMAND} -E rm -rf ${gen_java} ${CMAKE_CURRENT_BINARY_DIR}/classes
  COMMAND ${LCM_GEN} --java --jpath ${gen_java} ${RRR_LCM_FILES}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/classes
  COMMAND ${Java_JAVAC_EXECUTABLE} -nowarn -cp ${LCM_JAR} -d ${CMAKE_CURRENT_BINARY_DIR}/classes
          ${java_sources}
  COMMAND ${Java_JAR_EXECUTABLE} cf ${RRR_LCM_JAR} -C ${CMAKE_CURRENT_BINARY_DIR}/classes .
  DEPENDS ${RRR_LCM_FILES}
  COMMENT "lcm-gen + javac: rrr_msgs.jar for lcm-spy"
  VERBATIM)
add_custom_target(rrr_lcmtypes_java ALL DEPENDS ${RRR_LCM_JAR})
set(RRR_LCM_JAR_FILE ${LCM_JAR} CACHE INTERNAL "")

# The core's message structs and field lists (core_messages.cmake, included by target/) come
# from gen_core_messages.py; a .lcm it cannot turn into a fixed-size integer struct stops the
# build with "file:line: error: why". These rows check that message on malformed files, and the
# twin that the check fails on a good file.
find_program(RRR_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH REQUIRED)
set(_refused ${CMAKE_CURRENT_SOURCE_DIR}/malformed)
function(rrr_lcm_refusal_test name lcm expect)
  add_test(NAME ${name}
    COMMAND ${CMAKE_COMMAND} -DPYTHON=${RRR_PYTHON3} -DGEN=${CMAKE_CURRENT_SOURCE_DIR}/gen_core_messages.py
            -DLCM=${lcm} -DOUT=${CMAKE_CURRENT_BINARY_DIR}/refused/${name} "-DEXPECT=${lcm}:${expect}"
            -P ${_refused}/check_refused.cmake)
endfunction()
foreach(case
    "unknown_type_t|8: error: unknown type 'int33_t'"
    "missing_semicolon_t|7: error: expected ';' after field 'x_nm', found 'int32_t'"
    "double_field_t|7: error: type 'double' cannot be held"
    "variable_array_t|8: error: field 'theta_counts': size 'n' is not a decimal number")
  string(REPLACE "|" ";" case "${case}")
  list(GET case 0 type)
  list(GET case 1 why)
  rrr_lcm_refusal_test(lcm_core_messages_refuses_${type} ${_refused}/${type}.lcm "${why}")
endforeach()
rrr_lcm_refusal_test(lcm_core_messages_refusal_check_detects_acceptance
                     ${CMAKE_CURRENT_SOURCE_DIR}/sim_ack_t.lcm "")
set_tests_properties(lcm_core_messages_refusal_check_detects_acceptance PROPERTIES WILL_FAIL TRUE)
