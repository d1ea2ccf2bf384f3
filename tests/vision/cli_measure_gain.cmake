# `rrr measure` estimating the gain over a sequence of still frames (image files, as recorded):
# 12-bit frames whose camera file has no gain: the estimate becomes usable and is printed, at
# the renderer's gain within 5 %; the same frames with a camera file whose gain is 30 % off and
# --estimate-gain: the disagreement is said; with --no-estimate-gain nothing is estimated. Run
# by ctest with -DRRR=<path to rrr> -DDIR=<scratch directory>.
file(REMOVE_RECURSE ${DIR})
file(MAKE_DIRECTORY ${DIR})
include(${CMAKE_CURRENT_LIST_DIR}/cli_run.cmake)
run(${RRR} render --pose 10,-20,0.05 --seed 30 --bits 12 --count 24 --out ${DIR}/s.png)
file(GLOB frames ${DIR}/s-*.png)
list(LENGTH frames n)
if(NOT n EQUAL 24)
  message(FATAL_ERROR "rendered ${n} frames, not 24")
endif()
file(READ ${DIR}/s-camera.yaml cam)
if(NOT cam MATCHES "sensor_gain_e_per_dn: [^\n]*\n")
  message(FATAL_ERROR "no gain in the rendered camera file:\n${cam}")
endif()
string(REGEX REPLACE "sensor_gain_e_per_dn: [^\n]*\n" "" cam_no_gain "${cam}")
file(WRITE ${DIR}/no-gain-camera.yaml "${cam_no_gain}")
# The renderer's 12-bit gain is full well / 4125 = 2.4242 e-/DN: 30 % over it, 3.1515.
string(REGEX REPLACE "sensor_gain_e_per_dn: [^\n]*\n" "sensor_gain_e_per_dn: 3.1515\n" cam_off "${cam}")
file(WRITE ${DIR}/off-camera.yaml "${cam_off}")

run(${RRR} measure --camera ${DIR}/no-gain-camera.yaml --stage ${DIR}/s-stage.yaml ${frames})
message(STATUS "no gain in the camera file:\n${err}")
if(NOT err MATCHES "gain estimate usable after [0-9]+ still frames")
  message(FATAL_ERROR "no usable gain estimate:\n${err}")
endif()
# 2.4242 within 5 %: 2.30 .. 2.55.
if(NOT err MATCHES "gain estimate 2\\.(3[0-9]|4[0-9]|5[0-4])[0-9]* e-/DN \\+- [0-9.]+ % from 24 still frames in 1 segment\\(s\\): usable")
  message(FATAL_ERROR "no final gain estimate near 2.4242 e-/DN over the 24 frames:\n${err}")
endif()
if(err MATCHES "disagrees")
  message(FATAL_ERROR "a disagreement without a given gain:\n${err}")
endif()

run(${RRR} measure --camera ${DIR}/off-camera.yaml --stage ${DIR}/s-stage.yaml --estimate-gain ${frames})
message(STATUS "a camera file 30 % off, --estimate-gain:\n${err}")
if(NOT err MATCHES "the gain estimate disagrees with the given 3\\.1515 e-/DN")
  message(FATAL_ERROR "the disagreement is not said:\n${err}")
endif()

run(${RRR} measure --camera ${DIR}/off-camera.yaml --stage ${DIR}/s-stage.yaml ${frames})
if(err MATCHES "gain estimate")
  message(FATAL_ERROR "a gain estimate though the camera file gives one and no --estimate-gain:\n${err}")
endif()
run(${RRR} measure --camera ${DIR}/no-gain-camera.yaml --stage ${DIR}/s-stage.yaml --no-estimate-gain ${frames})
if(err MATCHES "gain estimate")
  message(FATAL_ERROR "a gain estimate with --no-estimate-gain:\n${err}")
endif()
