# Helpers shared by the ctest scripts (include()d with -P scripts).

# Fails with a message naming both files unless they have the same contents.
function(moeps_require_same_file a b what)
  file(READ ${a} ca)
  file(READ ${b} cb)
  if(NOT ca STREQUAL cb)
    message(FATAL_ERROR "${what}: ${b} differs from ${a}")
  endif()
endfunction()
