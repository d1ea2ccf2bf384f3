# Host-side conversions between doubles (mm, rad) and the wire units (nm, nrad, encoder counts)
# and the core's fixed-point formats: the one set every host layer uses. Header only; the core
# never includes it (it needs <cmath> and common/'s StageModel).
add_library(rrr_convert INTERFACE)
add_library(rrr::convert ALIAS rrr_convert)
target_include_directories(rrr_convert INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(rrr_convert INTERFACE rrr::core rrr::common)
