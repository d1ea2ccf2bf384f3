# Strict warnings for project code. Third-party headers come in as SYSTEM and stay quiet.
function(rrr_strict target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror)
  # GCC 12 at -O3 (CMake's default Release) reports -Wmaybe-uninitialized and -Wrestrict inside
  # libstdc++'s std::string for code that is correct (GCC PR105329, PR105651: a temporary's
  # string member, "," + std::to_string(n)). They stay warnings there, so such a build does not
  # fail on them; the tested build (scripts/build.sh: Release at -O2) keeps them errors.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_FLAGS_RELEASE MATCHES "-O3")
    target_compile_options(${target} PRIVATE
      "$<$<CONFIG:Release>:-Wno-error=maybe-uninitialized;-Wno-error=restrict>")
  endif()
endfunction()

# The control core: additionally no exceptions, no RTTI, and no silent conversions, so the same
# sources build unchanged for the Cortex-M4.
function(rrr_strict_core target)
  rrr_strict(${target})
  target_compile_options(${target} PRIVATE -fno-exceptions -fno-rtti -Wdouble-promotion
                                           -Wconversion -Wsign-conversion -Wshadow)
endfunction()
