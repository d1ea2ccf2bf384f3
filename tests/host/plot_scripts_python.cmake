# The plotting scripts run under the Python that `rrr` starts them with: their shebang is the
# default of run_plot_script() (host/cli/cli_common.cpp, /usr/bin/python3; RRR_PYTHON overrides
# both ways of starting them), so a script run by hand finds the same matplotlib. Run by ctest with
# -DSRC=<source tree>.
file(READ ${SRC}/host/cli/cli_common.cpp cli)
string(REGEX MATCH "\"(/[^\"]*python[^\"]*)\"" found "${cli}")
set(python "${CMAKE_MATCH_1}")
if(NOT python)
  message(FATAL_ERROR "no default Python path in host/cli/cli_common.cpp")
endif()
file(GLOB scripts ${SRC}/scripts/*.py)
list(LENGTH scripts n)
if(n LESS 5)
  message(FATAL_ERROR "only ${n} scripts in ${SRC}/scripts")
endif()
foreach(s ${scripts})
  file(STRINGS ${s} first LIMIT_COUNT 1)
  if(NOT first STREQUAL "#!${python}")
    get_filename_component(name ${s} NAME)
    message(STATUS "${name}: shebang '${first}', expected '#!${python}'")  # one line, for the twin
    message(FATAL_ERROR "${s}: shebang '${first}', expected '#!${python}' (the Python rrr starts the scripts with)")
  endif()
endforeach()
message(STATUS "${n} plotting scripts start with #!${python}")
