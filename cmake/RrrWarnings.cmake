# Strict warnings for project code. Third-party headers come in as SYSTEM and stay quiet.
function(rrr_strict target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Werror)
endfunction()

# The control core: additionally no exceptions, no RTTI, and no silent conversions, so the same
# sources build unchanged for the Cortex-M4.
function(rrr_strict_core target)
  rrr_strict(${target})
  target_compile_options(${target} PRIVATE -fno-exceptions -fno-rtti -Wdouble-promotion
                                           -Wconversion -Wsign-conversion -Wshadow)
endfunction()
