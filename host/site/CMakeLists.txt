# The site file (/etc/rrr/site.yaml) and the state folder (/var/lib/rrr): what every process and
# `rrr` command of one installation takes unless its command line says otherwise, and where what
# the site learns is kept. Reads files only: no bus, no device.
add_library(rrr_site src/site.cpp src/state.cpp src/site_options.cpp)
add_library(rrr::site ALIAS rrr_site)
target_include_directories(rrr_site PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rrr_site PUBLIC CLI11::CLI11 PRIVATE rrr::common rrr::records rrr::runtime rrr::bridge_baud_rates yaml-cpp)
rrr_strict(rrr_site)
