# Compile flags of the fuzz build (-DGTBUILD_FUZZ=ON, clang only): every
# target is built with AddressSanitizer + UndefinedBehaviorSanitizer, the code
# the harnesses fuzz also with libFuzzer's coverage instrumentation (below).
# Included by the top-level CMakeLists.txt before any target is defined; the
# harnesses are in fuzz/CMakeLists.txt. Use a separate build directory
# (scripts/lib/clang-tree.sh: build-asan/, which holds the test suite too:
# scripts/sanitize.sh runs it).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "GTBUILD_FUZZ needs clang (libFuzzer): cmake -DCMAKE_CXX_COMPILER=clang++-14 -DGTBUILD_FUZZ=ON")
endif()
if(GTBUILD_SANITIZE)
  message(FATAL_ERROR "GTBUILD_FUZZ already builds with ASan+UBSan: leave GTBUILD_SANITIZE off")
endif()
# Debug information comes from the build type (scripts/lib/clang-tree.sh: -O1 -g1).
# AddressSanitizer and UndefinedBehaviorSanitizer on every target.
add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
add_link_options(-fsanitize=address,undefined)
# Same reason as GTBUILD_SANITIZE: keep the allocator of Debian's (unsanitized) PCL.
add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)

# libFuzzer's coverage instrumentation (-fsanitize=fuzzer-no-link: a counter on
# every edge, a hook on every comparison) only on the code the harnesses
# fuzz: the parsers and validators of config, io, pipeline, the core files
# the harnesses reach (edit checks, burst filter, metrics, images, cameras),
# and the targets themselves (gtbuild_fuzz_coverage and a source property,
# set where those are defined). Not on the labelling and clustering core, the
# synthetic generator or the tests: no harness mutates their inputs, and the
# hooks made the sanitizer suite, which runs them for real, 2-3x slower
# (docs/ci.md, "Time").
function(gtbuild_fuzz_coverage)
  foreach(target IN LISTS ARGN)
    target_compile_options(${target} PRIVATE -fsanitize=fuzzer-no-link)
  endforeach()
endfunction()
