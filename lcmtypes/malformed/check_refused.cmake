# Runs lcmtypes/gen_core_messages.py on one .lcm file and passes only if the generator refuses
# it: a non-zero exit, stderr starting with EXPECT ("<file>:<line>: error: <why>"), and no header
# written. Its twin runs it on a good file and must fail (WILL_FAIL), so this check can fail.
#   cmake -DPYTHON=... -DGEN=... -DLCM=<file> -DOUT=<scratch dir> -DEXPECT=<text> -P check_refused.cmake
file(REMOVE_RECURSE ${OUT})
execute_process(COMMAND ${PYTHON} ${GEN} --out ${OUT} ${LCM}
                RESULT_VARIABLE rc ERROR_VARIABLE err)
if(rc EQUAL 0)
  message(FATAL_ERROR "the generator accepted ${LCM}")
endif()
string(FIND "${err}" "${EXPECT}" at)
if(NOT at EQUAL 0)
  message(FATAL_ERROR "the generator's message is\n  ${err}\nnot\n  ${EXPECT}")
endif()
if(EXISTS ${OUT})
  message(FATAL_ERROR "the generator refused ${LCM} but wrote ${OUT}")
endif()
message(STATUS "refused: ${err}")
