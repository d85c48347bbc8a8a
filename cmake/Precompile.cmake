# Precompiled headers (docs/ci.md, "Compile time"): the heavy headers that
# most files of a target include, parsed once per target instead of once per
# file. -DGTBUILD_PCH=OFF builds without them (every file still includes what
# it uses; CI builds with them, in both compilers).
option(GTBUILD_PCH "Precompile the heavy headers of each target" ON)

function(gtbuild_precompile target)
  if(GTBUILD_PCH)
    target_precompile_headers(${target} PRIVATE ${ARGN})
  endif()
endfunction()
