# One place that sets the warnings of every gtbuild target.
function(gtbuild_set_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Wcast-align
    -Wunused -Woverloaded-virtual -Wnull-dereference
    -Wformat=2 -Wimplicit-fallthrough)
  if(GTBUILD_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
