# LCM message types, one .lcm file per type in package `rrr_msgs`. Generated C++ headers form the
# interface library rrr::lcmtypes; a Java jar of the same types lets lcm-spy decode every channel.
file(GLOB RRR_LCM_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.lcm)
if(NOT RRR_LCM_FILES)
  return()
endif()
