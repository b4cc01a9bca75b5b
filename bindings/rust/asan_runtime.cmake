# skewmag_binding_asan_runtime(<var>): the absolute path of the ASan runtime
# to LD_PRELOAD into a host process (python, cargo's test binaries) that
# loads an ASan-instrumented libskewmag; empty when the build is not ASan or
# the compiler has no shared runtime (clang links its runtime statically).
function(skewmag_binding_asan_runtime out)
  set(rt "")
  if("${CMAKE_C_FLAGS} ${CMAKE_SHARED_LINKER_FLAGS}" MATCHES "-fsanitize=[^ ]*address")
    execute_process(COMMAND ${CMAKE_C_COMPILER} -print-file-name=libasan.so
      OUTPUT_VARIABLE rt OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
    if(NOT IS_ABSOLUTE "${rt}" OR NOT EXISTS "${rt}")
      set(rt "")
    endif()
  endif()
  set(${out} "${rt}" PARENT_SCOPE)
endfunction()
