# The operator's view (rrr-view): the latest of the bus as a JSON snapshot (pure), the rules for
# who may move the stage (pure), the node that listens and sends, and the HTTP server
# (cpp-httplib, Debian's libcpp-httplib-dev: docs/operator-view.md says why). The page is one
# HTML file compiled in, so the program needs no data folder to serve it.
find_package(PkgConfig REQUIRED)
pkg_check_modules(CPPHTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

set(_page ${CMAKE_CURRENT_SOURCE_DIR}/page/view.html)
set(_page_cpp ${CMAKE_CURRENT_BINARY_DIR}/view_page.cpp)
add_custom_command(OUTPUT ${_page_cpp}
  COMMAND ${CMAKE_COMMAND} -DIN=${_page} -DOUT=${_page_cpp} -P ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  DEPENDS ${_page} ${CMAKE_CURRENT_SOURCE_DIR}/embed_page.cmake
  COMMENT "rrr-view: the page compiled in"
  VERBATIM)

add_library(rrr_view src/snapshot.cpp src/requests.cpp src/view_node.cpp src/server.cpp ${_page_cpp})
add_library(rrr::view ALIAS rrr_view)
target_include_directories(rrr_view PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rrr_view PUBLIC rrr::system rrr::runtime rrr::lcmtypes rrr::common
                               PRIVATE rrr::bridge PkgConfig::CPPHTTPLIB)
rrr_strict(rrr_view)
