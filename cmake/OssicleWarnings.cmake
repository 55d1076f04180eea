# Warnings as the house asks: -Wall -Wextra clean. OSSICLE_WERROR turns them into errors
# (CI sets it, so a new warning fails the build).
option(OSSICLE_WERROR "Treat warnings as errors" OFF)
function(ossicle_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor)
  if(OSSICLE_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
