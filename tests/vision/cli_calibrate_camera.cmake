# `rrr calibrate camera` as a user meets it: three rendered board views and a file that does not
# exist calibrate, with the missing file named in the output and none of OpenCV's own log lines on
# stderr; a view of another size stops the run with an error naming that file and both sizes. Run by
# ctest with -DRRR=<path to rrr> -DDIR=<scratch directory>.
file(REMOVE_RECURSE ${DIR})
file(MAKE_DIRECTORY ${DIR})
include(${CMAKE_CURRENT_LIST_DIR}/cli_run.cmake)
run(${RRR} render --target board --views 3 --out ${DIR}/b.png)
set(views ${DIR}/b-0000.png ${DIR}/b-0001.png ${DIR}/b-0002.png)
# OpenCV logs "[ WARN:0@0.1] global loadsave.cpp ... imread_(...): can't open/read file" for a
# missing image unless its log is off.
run(${RRR} calibrate camera --out ${DIR}/c.yaml ${views} ${DIR}/missing.png)
if(err MATCHES "\\[ *(WARN|INFO|ERROR|DEBUG)" OR err MATCHES "global ")
  message(FATAL_ERROR "OpenCV's log on stderr:\n${err}")
endif()
if(NOT out MATCHES "\nviews_used,3\n" OR NOT out MATCHES "\nunreadable,${DIR}/missing\\.png\n")
  message(FATAL_ERROR "calibration output without 3 views used and the missing file named:\n${out}")
endif()
# A 4 x 3 grey image (plain PGM) among the 2048 x 2048 views.
file(WRITE ${DIR}/small.pgm "P2\n4 3\n255\n0 0 0 0\n0 0 0 0\n0 0 0 0\n")
execute_process(COMMAND ${RRR} calibrate camera --out ${DIR}/d.yaml ${DIR}/b-0000.png ${DIR}/small.pgm ${DIR}/b-0001.png
                RESULT_VARIABLE rc OUTPUT_VARIABLE o ERROR_VARIABLE e)
set(want "calibration images differ in size: ${DIR}/small.pgm is 4x3 px, ${DIR}/b-0000.png is 2048x2048 px")
string(FIND "${e}" "${want}" at)
if(rc EQUAL 0 OR at LESS 0)
  message(FATAL_ERROR "a view of another size: exit ${rc}, expected a failure saying \"${want}\":\n${e}")
endif()
if(EXISTS ${DIR}/d.yaml)
  message(FATAL_ERROR "a failed calibration wrote its camera file")
endif()
file(REMOVE_RECURSE ${DIR})
