# Runs the golden scenarios on x86 and in the Cortex-M4 image under QEMU and requires the two
# outputs to be identical byte for byte (cmake -P).
#   -DHOST=rrr_golden_host -DQEMU=qemu-system-arm -DIMAGE=rrr_mcu_image.elf -DOUT_DIR=dir
#   [-DQEMU_TIMEOUT=120]
cmake_minimum_required(VERSION 3.25)
if(NOT DEFINED QEMU_TIMEOUT)
  set(QEMU_TIMEOUT 120)
endif()
execute_process(COMMAND ${HOST} OUTPUT_VARIABLE host_out RESULT_VARIABLE host_rc)
if(NOT host_rc EQUAL 0)
  message(FATAL_ERROR "x86 golden run failed: ${host_rc}")
endif()
# QEMU 7.2 writes the semihosting console (SYS_WRITE0) to stderr; stdout carries the (unused)
# serial port and monitor of -nographic.
execute_process(
  COMMAND ${QEMU} -M netduinoplus2 -nographic -semihosting-config enable=on,target=native
          -kernel ${IMAGE}
  INPUT_FILE /dev/null
  OUTPUT_VARIABLE mcu_stdout ERROR_VARIABLE mcu_out RESULT_VARIABLE mcu_rc
  TIMEOUT ${QEMU_TIMEOUT})
# Lines starting with '#' are the image's own diagnostics (stack high-water): reported, not compared.
string(REGEX MATCHALL "(^|\n)#[^\n]*" diag "${mcu_out}")
string(REGEX REPLACE "(^|\n)#[^\n]*" "" mcu_out "${mcu_out}")
foreach(d IN LISTS diag)
  string(STRIP "${d}" d)
  message(STATUS "MCU ${d}")
endforeach()
file(WRITE ${OUT_DIR}/golden_x86.txt "${host_out}")
file(WRITE ${OUT_DIR}/golden_mcu.txt "${mcu_out}")
if(NOT mcu_rc EQUAL 0)
  message(FATAL_ERROR "QEMU run failed (${mcu_rc}): ${mcu_out} ${mcu_stdout}")
endif()
string(LENGTH "${host_out}" n_host)
if(n_host LESS 1000)
  message(FATAL_ERROR "x86 golden output suspiciously short (${n_host} bytes)")
endif()
if(NOT host_out STREQUAL mcu_out)
  string(REPLACE "\n" ";" hl "${host_out}")
  string(REPLACE "\n" ";" ml "${mcu_out}")
  list(LENGTH hl nh)
  list(LENGTH ml nm)
  set(i 0)
  foreach(h IN LISTS hl)
    if(i LESS nm)
      list(GET ml ${i} m)
    else()
      set(m "<missing>")
    endif()
    if(NOT h STREQUAL m)
      message(FATAL_ERROR "golden outputs differ at line ${i} (x86 ${nh} lines, MCU ${nm}):\n  x86: ${h}\n  mcu: ${m}\n(see ${OUT_DIR}/golden_*.txt)")
    endif()
    math(EXPR i "${i} + 1")
  endforeach()
  message(FATAL_ERROR "golden outputs differ (x86 ${nh} lines, MCU ${nm})")
endif()
string(REGEX MATCHALL "\n" nl "${host_out}")
list(LENGTH nl lines)
message(STATUS "golden scenarios identical on x86 and Cortex-M4: ${lines} lines, ${n_host} bytes")
