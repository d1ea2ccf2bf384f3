# Debian packages of the stage software (CPack, DEB): `scripts/package.sh` builds them.
#   rrr-stage           the host programs, their data, the docs, the systemd units, the site
#                       file /etc/rrr/site.yaml (a conffile) and the rrr user with /var/lib/rrr
#   rrr-stage-firmware  the STM32F405 images, rrr-boot-record and rrr-flash-firmware
#   rrr-stage-dev       the core's and host layers' headers, static libraries, rrrConfig.cmake
# The version is the programs' one (cmake/RrrVersion.cmake); dependencies on shared libraries
# are computed by dpkg-shlibdeps.
set(RRR_MAINTAINER "rrr-stage developers <rrr-stage@lab.invalid>")

# ---- what only the packages (or a prefix install) carry: units, site file ----------------------
# For the prefix /usr (the packages) the site file goes to /etc/rrr and the units to
# /lib/systemd/system, as Debian has them; for any other prefix P, under P (P/etc/rrr,
# P/lib/systemd/system), so that an install into a scratch prefix writes nothing outside it.
file(GLOB RRR_UNIT_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/packaging/systemd/*.service
                                           ${PROJECT_SOURCE_DIR}/packaging/systemd/*.target)
install(CODE "
  if(CMAKE_INSTALL_PREFIX STREQUAL \"/usr\")
    set(_etc /etc)
    set(_units /lib/systemd/system)
  else()
    set(_etc \${CMAKE_INSTALL_PREFIX}/etc)
    set(_units \${CMAKE_INSTALL_PREFIX}/lib/systemd/system)
  endif()
  file(INSTALL ${RRR_UNIT_FILES} DESTINATION \${_units})
  file(INSTALL ${PROJECT_SOURCE_DIR}/packaging/site.yaml.example DESTINATION \${_etc}/rrr RENAME site.yaml)
" COMPONENT host)
install(FILES ${PROJECT_SOURCE_DIR}/packaging/site.yaml.example DESTINATION ${CMAKE_INSTALL_DATADIR}/rrr COMPONENT host)

# ---- Debian's files in each package's doc folder: copyright and changelog --------------------------
execute_process(COMMAND git rev-parse --short=7 HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE RRR_GIT_HASH OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT RRR_GIT_HASH)
  set(RRR_GIT_HASH "(none: not a git checkout)")
endif()
execute_process(COMMAND git log -1 --format=%cD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE RRR_CHANGELOG_DATE OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT RRR_CHANGELOG_DATE)
  set(RRR_CHANGELOG_DATE "Thu, 01 Jan 2026 00:00:00 +0000")
endif()
find_program(RRR_GZIP gzip REQUIRED)
foreach(comp host firmware dev)
  if(comp STREQUAL "host")
    set(RRR_PACKAGE_NAME rrr-stage)
  else()
    set(RRR_PACKAGE_NAME rrr-stage-${comp})
  endif()
  set(_dir ${PROJECT_BINARY_DIR}/packaging/${RRR_PACKAGE_NAME})
  configure_file(${PROJECT_SOURCE_DIR}/packaging/debian/changelog.in ${_dir}/changelog @ONLY)
  # gzip -n: no name or time stamp in the file, so the same sources give the same package.
  execute_process(COMMAND ${RRR_GZIP} -9nf ${_dir}/changelog)
  install(FILES ${_dir}/changelog.gz DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/doc/${RRR_PACKAGE_NAME} COMPONENT ${comp})
  install(FILES ${PROJECT_SOURCE_DIR}/packaging/debian/copyright
          DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/doc/${RRR_PACKAGE_NAME} COMPONENT ${comp})
endforeach()
# The host package's maintainer scripts and conffiles, under the names dpkg gives them.
set(_control ${PROJECT_BINARY_DIR}/packaging/control-host)
foreach(f postinst prerm postrm conffiles)
  configure_file(${PROJECT_SOURCE_DIR}/packaging/debian/host.${f} ${_control}/${f} COPYONLY)
endforeach()

# ---- a manual page for every program, from its --help and --version (help2man) ---------------------
find_program(RRR_HELP2MAN help2man REQUIRED)
set(_man_dir ${PROJECT_BINARY_DIR}/man)
set(_man_pages)
foreach(entry
    "rrr:host:host tools of the vision-guided 3-RRR positioning stage"
    "rrr-vision:host:LED marker measurement of the platform pose on LCM"
    "rrr-controller:host:the controller of the 3-RRR stage on LCM, on this PC"
    "rrr-serial-bridge:host:the controller firmware on a serial line, bridged to LCM"
    "rrr-stage:host:the simulated 3-RRR stage (drives, encoders, mechanism, camera) on LCM"
    "rrr-view:host:the operator's view of the running stage in a browser, and moving it with a token"
    "rrr-stall-probe:host:wake-up latency of this machine beside steal time and page faults"
    "rrr-boot-record:firmware:the boot record the controller firmware reads from flash"
    "rrr-flash-firmware:firmware:flash the controller firmware to an STM32F405 board")
  string(REPLACE ":" ";" entry "${entry}")
  list(GET entry 0 prog)
  list(GET entry 1 comp)
  list(GET entry 2 what)
  if(prog STREQUAL "rrr-flash-firmware")
    # Under its installed name, which it prints for --version.
    configure_file(${PROJECT_SOURCE_DIR}/scripts/flash-firmware.sh ${_man_dir}/bin/rrr-flash-firmware COPYONLY)
    set(_exe ${_man_dir}/bin/rrr-flash-firmware)
    set(_dep ${PROJECT_SOURCE_DIR}/scripts/flash-firmware.sh rrr-boot-record)
  else()
    set(_exe $<TARGET_FILE:${prog}>)
    set(_dep ${prog})
  endif()
  add_custom_command(OUTPUT ${_man_dir}/${prog}.1.gz
    COMMAND ${CMAKE_COMMAND} -E make_directory ${_man_dir}
    COMMAND ${CMAKE_COMMAND} -E env RRR_BOOT_RECORD=$<TARGET_FILE:rrr-boot-record> RRR_SITE=none
            ${RRR_HELP2MAN} --no-info --no-discard-stderr --name=${what} --output=${_man_dir}/${prog}.1 ${_exe}
    COMMAND ${RRR_GZIP} -9nf ${_man_dir}/${prog}.1
    DEPENDS ${_dep}
    COMMENT "help2man: ${prog}.1"
    VERBATIM)
  list(APPEND _man_pages ${_man_dir}/${prog}.1.gz)
  install(FILES ${_man_dir}/${prog}.1.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT ${comp})
endforeach()
add_custom_target(rrr_man_pages ALL DEPENDS ${_man_pages})

# The findings of lintian the firmware package keeps, each with its reason (the file's comments).
install(FILES ${PROJECT_SOURCE_DIR}/packaging/debian/firmware.lintian-overrides
        DESTINATION ${CMAKE_INSTALL_DATAROOTDIR}/lintian/overrides RENAME rrr-stage-firmware COMPONENT firmware)

# ---- CPack ------------------------------------------------------------------------------------------
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME rrr-stage)
set(CPACK_PACKAGE_VENDOR "rrr-stage developers")
set(CPACK_PACKAGE_CONTACT ${RRR_MAINTAINER})
set(CPACK_PACKAGE_VERSION ${RRR_VERSION})
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
# No CPACK_PACKAGE_DESCRIPTION_SUMMARY: each package's description below starts with its own.
set(CPACK_COMPONENTS_ALL host firmware dev)
set(CPACK_DEB_COMPONENT_INSTALL ON)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_VERSION ${RRR_VERSION})
set(CPACK_DEBIAN_PACKAGE_MAINTAINER ${RRR_MAINTAINER})
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_PRIORITY optional)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_GENERATE_SHLIBS OFF)
set(CPACK_STRIP_FILES ON)
set(CPACK_DEBIAN_COMPRESSION_TYPE xz)

set(CPACK_DEBIAN_HOST_PACKAGE_NAME rrr-stage)
set(CPACK_DEBIAN_HOST_PACKAGE_SECTION science)
# The plotting scripts run Debian's python3 with matplotlib; postinst makes the user (adduser).
set(CPACK_DEBIAN_HOST_PACKAGE_DEPENDS "adduser, python3, python3-matplotlib, python3-numpy")
set(CPACK_DEBIAN_HOST_PACKAGE_RECOMMENDS "aravis-tools")
set(CPACK_DEBIAN_HOST_PACKAGE_SUGGESTS "rrr-stage-firmware, liblcm-java")
set(CPACK_DEBIAN_HOST_DESCRIPTION "controller software of a vision-guided 3-RRR positioning stage
The host side of the stage controller: the vision service (LED markers
measured by a camera through Aravis, or the simulated camera), the x86
controller, the serial bridge to the controller firmware, the simulated
stage for a bench without hardware, and the rrr command line (moves,
experiments, calibration, rrr doctor, the drive check). systemd units
start them (rrr.target, rrr-sim.target); /etc/rrr/site.yaml configures
them.")
set(CPACK_DEBIAN_HOST_PACKAGE_CONTROL_EXTRA ${_control}/postinst ${_control}/prerm ${_control}/postrm ${_control}/conffiles)
set(CPACK_DEBIAN_HOST_PACKAGE_CONTROL_STRICT_PERMISSION ON)

set(CPACK_DEBIAN_FIRMWARE_PACKAGE_NAME rrr-stage-firmware)
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_SECTION electronics)
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_RECOMMENDS "openocd | stlink-tools")
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_SUGGESTS "qemu-system-arm")
set(CPACK_DEBIAN_FIRMWARE_DESCRIPTION "STM32F405 firmware of the 3-RRR stage controller
The fixed-point control core and its serial shell built for the
STM32F405 (Olimex STM32-H405): the images as ELF, binary and Intel hex,
rrr-boot-record for the boot record in flash, and rrr-flash-firmware to
write both with OpenOCD or st-flash.")
set(CPACK_DEBIAN_FIRMWARE_PACKAGE_ARCHITECTURE amd64)

set(CPACK_DEBIAN_DEV_PACKAGE_NAME rrr-stage-dev)
set(CPACK_DEBIAN_DEV_PACKAGE_SECTION libdevel)
set(CPACK_DEBIAN_DEV_PACKAGE_DEPENDS
    "rrr-stage (= ${RRR_VERSION}), libeigen3-dev, libyaml-cpp-dev, libopencv-dev, libhwy-dev, libceres-dev, liblcm-dev")
set(CPACK_DEBIAN_DEV_DESCRIPTION "3-RRR stage controller: headers and static libraries
The control core (fixed point, allocation free), the shared kinematics
and the host layers of the stage controller as static libraries with
their headers, and the CMake package configuration: find_package(rrr
CONFIG), then link rrr::core, rrr::common and the others.")
include(CPack)
