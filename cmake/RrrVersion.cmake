# The version every program and package gives, from git: the last tag vX.Y.Z and the commits
# since (X.Y.Z, or X.Y.Z+N.gHASH), or with no tag the project's version and the commit count
# (PROJECT_VERSION+N.gHASH: N grows with every commit, so a later build is a later Debian version).
# Outside a git checkout (a source tarball) it is PROJECT_VERSION. Configuration is redone when
# HEAD moves, so the version follows the checkout.
function(rrr_git_version out_var)
  set(_v ${PROJECT_VERSION})
  find_package(Git QUIET)
  if(GIT_FOUND)
    execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --short=7 HEAD
                    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE _hash
                    RESULT_VARIABLE _rc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
  endif()
  if(GIT_FOUND AND _rc EQUAL 0)
    execute_process(COMMAND ${GIT_EXECUTABLE} describe --tags --match "v[0-9]*" --long
                    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE _desc
                    RESULT_VARIABLE _drc OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(_drc EQUAL 0 AND _desc MATCHES "^v([0-9][0-9.]*)-([0-9]+)-g([0-9a-f]+)$")
      set(_tag ${CMAKE_MATCH_1})
      set(_n ${CMAKE_MATCH_2})
      if(_n EQUAL 0)
        set(_v ${_tag})
      else()
        set(_v "${_tag}+${_n}.g${_hash}")
      endif()
    else()
      execute_process(COMMAND ${GIT_EXECUTABLE} rev-list --count HEAD
                      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE _n
                      OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
      set(_v "${PROJECT_VERSION}+${_n}.g${_hash}")
    endif()
    # Configuration is redone when HEAD, the branch it is on, or the packed refs move.
    set(_watch HEAD packed-refs)
    execute_process(COMMAND ${GIT_EXECUTABLE} symbolic-ref -q HEAD
                    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE _ref
                    RESULT_VARIABLE _src OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(_src EQUAL 0)
      list(APPEND _watch ${_ref})
    endif()
    foreach(_what ${_watch})
      execute_process(COMMAND ${GIT_EXECUTABLE} rev-parse --path-format=absolute --git-path ${_what}
                      WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} OUTPUT_VARIABLE _p OUTPUT_STRIP_TRAILING_WHITESPACE)
      if(EXISTS ${_p})
        set_property(DIRECTORY ${PROJECT_SOURCE_DIR} APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${_p})
      endif()
    endforeach()
  endif()
  set(${out_var} ${_v} PARENT_SCOPE)
endfunction()
