# Installing the stage software: `cmake --install build --prefix P` puts
#   P/bin/                     the programs (rrr, rrr-vision, rrr-controller, rrr-serial-bridge,
#                              rrr-stage, rrr-stall-probe, rrr-boot-record, rrr-flash-firmware)
#   P/share/rrr/models/        the shipped model files
#   P/share/rrr/scripts/       the plotting scripts `rrr` runs
#   P/lib/rrr/firmware/        the STM32F405 images (.elf, .bin, .hex: code of another processor,
#                              so under lib/, not share/)
#   P/share/doc/rrr-stage/     the docs
#   P/include/, P/lib/         the core's and the host layers' headers and static libraries
#   P/lib/cmake/rrr/           rrrConfig.cmake: find_package(rrr CONFIG), targets rrr::core ...
# A program finds its data from its own path (rrr/install_paths.hpp). The build tree has the
# same data in build/share/rrr, so that programs and tests there find it by the same rule.
include(GNUInstallDirs)
# Debian keeps a package's docs in share/doc/<package>: the host package's name, unless given.
if(CMAKE_INSTALL_DOCDIR STREQUAL "${CMAKE_INSTALL_DATAROOTDIR}/doc/${PROJECT_NAME}")
  set(CMAKE_INSTALL_DOCDIR ${CMAKE_INSTALL_DATAROOTDIR}/doc/rrr-stage)
endif()
include(CMakePackageConfigHelpers)

set(RRR_DATA_BUILD_DIR ${PROJECT_BINARY_DIR}/share/rrr)
set(RRR_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/rrr)
set(RRR_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/rrr)

# ---- the data, staged in the build tree and installed ------------------------------------------
file(GLOB RRR_MODEL_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/common/models/*.yaml)
file(GLOB RRR_PLOT_SCRIPTS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/scripts/plot_*.py)
set(_staged)
foreach(_f ${RRR_MODEL_FILES})
  get_filename_component(_n ${_f} NAME)
  list(APPEND _staged ${RRR_DATA_BUILD_DIR}/models/${_n})
  add_custom_command(OUTPUT ${RRR_DATA_BUILD_DIR}/models/${_n}
    COMMAND ${CMAKE_COMMAND} -E copy ${_f} ${RRR_DATA_BUILD_DIR}/models/${_n} DEPENDS ${_f} VERBATIM)
endforeach()
foreach(_f ${RRR_PLOT_SCRIPTS})
  get_filename_component(_n ${_f} NAME)
  list(APPEND _staged ${RRR_DATA_BUILD_DIR}/scripts/${_n})
  add_custom_command(OUTPUT ${RRR_DATA_BUILD_DIR}/scripts/${_n}
    COMMAND ${CMAKE_COMMAND} -E copy ${_f} ${RRR_DATA_BUILD_DIR}/scripts/${_n} DEPENDS ${_f} VERBATIM)
endforeach()
add_custom_target(rrr_data ALL DEPENDS ${_staged})
# At configure time too, so that a program built alone (ninja rrr) finds its models at once.
file(COPY ${RRR_MODEL_FILES} DESTINATION ${RRR_DATA_BUILD_DIR}/models)
file(COPY ${RRR_PLOT_SCRIPTS} DESTINATION ${RRR_DATA_BUILD_DIR}/scripts)

install(FILES ${RRR_MODEL_FILES} DESTINATION ${RRR_INSTALL_DATADIR}/models COMPONENT host)
install(PROGRAMS ${RRR_PLOT_SCRIPTS} DESTINATION ${RRR_INSTALL_DATADIR}/scripts COMPONENT host)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT host
        PATTERN "data" EXCLUDE)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT host)

# ---- the programs ---------------------------------------------------------------------------------
install(TARGETS rrr rrr-vision rrr-controller rrr-serial-bridge rrr-stage rrr-view rrr-stall-probe
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT host)

# ---- the firmware: images, the boot record tool and the flashing command ----------------------------
install(TARGETS rrr-boot-record RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT firmware)
install(PROGRAMS ${PROJECT_SOURCE_DIR}/scripts/flash-firmware.sh DESTINATION ${CMAKE_INSTALL_BINDIR}
        RENAME rrr-flash-firmware COMPONENT firmware)
if(RRR_BUILD_MCU_IMAGE)
  get_property(_fw GLOBAL PROPERTY RRR_MCU_FIRMWARE)
  get_property(_img GLOBAL PROPERTY RRR_MCU_IMAGE)
  get_filename_component(_fw_dir ${_fw} DIRECTORY)
  install(FILES ${_fw} ${_fw_dir}/rrr_mcu_firmware.bin ${_fw_dir}/rrr_mcu_firmware.hex ${_img}
          DESTINATION lib/rrr/firmware COMPONENT firmware)
endif()

# ---- the libraries, their headers and the package configuration -----------------------------------
# The core (fixed point, the firmware's own code), the shared kinematics, and the host layers a
# program of another project builds on. Each exported as rrr::<name> (rrr_core -> rrr::core).
set(RRR_EXPORTED_LIBRARIES
  rrr_core_messages rrr_core rrr_wire rrr_shell rrr_version rrr_common
  rrr_lcmtypes rrr_runtime rrr_controller_node rrr_firmware_link rrr_bridge
  rrr_vision rrr_vision_kernels rrr_calibration rrr_convert rrr_records rrr_sim rrr_sim_node rrr_sim_camera rrr_vision_node)

# Include folders of the source and build trees are the build's; installed, every header is under
# P/include. Each such folder's headers are installed as they are laid out there.
set(_header_dirs)
foreach(_t ${RRR_EXPORTED_LIBRARIES})
  string(REGEX REPLACE "^rrr_" "" _export_name ${_t})
  set_target_properties(${_t} PROPERTIES EXPORT_NAME ${_export_name})
  foreach(_prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
    get_target_property(_dirs ${_t} ${_prop})
    if(NOT _dirs)
      continue()
    endif()
    set(_new)
    foreach(_d ${_dirs})
      string(FIND "${_d}" "${PROJECT_SOURCE_DIR}/" _in_src)
      string(FIND "${_d}" "${PROJECT_BINARY_DIR}/" _in_bin)
      if(_in_src EQUAL 0 OR _in_bin EQUAL 0)
        list(APPEND _new "$<BUILD_INTERFACE:${_d}>")
        list(APPEND _header_dirs ${_d})
      else()
        list(APPEND _new ${_d})
      endif()
    endforeach()
    list(APPEND _new "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>")
    list(REMOVE_DUPLICATES _new)
    set_target_properties(${_t} PROPERTIES ${_prop} "${_new}")
  endforeach()
endforeach()
list(REMOVE_DUPLICATES _header_dirs)
foreach(_d ${_header_dirs})
  install(DIRECTORY ${_d}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} COMPONENT dev
          FILES_MATCHING PATTERN "*.hpp" PATTERN "*.h")
endforeach()

install(TARGETS ${RRR_EXPORTED_LIBRARIES} EXPORT rrrTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR} COMPONENT dev)
# Installed static libraries without their debug sections, as Debian ships them (-dev packages).
install(CODE "
  file(GLOB _archives \"\$ENV{DESTDIR}\${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_LIBDIR}/librrr_*.a\")
  foreach(_a \${_archives})
    execute_process(COMMAND ${CMAKE_STRIP} --strip-debug \${_a} RESULT_VARIABLE _rc)
    if(NOT _rc EQUAL 0)
      message(FATAL_ERROR \"strip --strip-debug \${_a} failed\")
    endif()
  endforeach()
" COMPONENT dev)
install(EXPORT rrrTargets NAMESPACE rrr:: DESTINATION ${RRR_INSTALL_CMAKEDIR} COMPONENT dev)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/rrrConfig.cmake.in
  ${PROJECT_BINARY_DIR}/rrrConfig.cmake INSTALL_DESTINATION ${RRR_INSTALL_CMAKEDIR} PATH_VARS RRR_INSTALL_DATADIR)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/rrrConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/rrrConfig.cmake ${PROJECT_BINARY_DIR}/rrrConfigVersion.cmake
        DESTINATION ${RRR_INSTALL_CMAKEDIR} COMPONENT dev)
