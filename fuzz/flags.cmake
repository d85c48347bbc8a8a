# Compile flags of the fuzz build (-DGTBUILD_FUZZ=ON, clang only): every
# gtbuild library is built with coverage instrumentation for libFuzzer and with
# AddressSanitizer + UndefinedBehaviorSanitizer. Included by the top-level
# CMakeLists.txt before any target is defined; the harnesses are in
# fuzz/CMakeLists.txt. Use a separate build directory (scripts/lib/clang-tree.sh:
# build-asan/, which holds the test suite too: scripts/sanitize.sh runs it).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "GTBUILD_FUZZ needs clang (libFuzzer): cmake -DCMAKE_CXX_COMPILER=clang++-14 -DGTBUILD_FUZZ=ON")
endif()
if(GTBUILD_SANITIZE)
  message(FATAL_ERROR "GTBUILD_FUZZ already builds with ASan+UBSan: leave GTBUILD_SANITIZE off")
endif()
# Debug information comes from the build type (scripts/lib/clang-tree.sh: -O1 -g1).
add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                    -fno-sanitize-recover=undefined)
add_link_options(-fsanitize=address,undefined)
# Same reason as GTBUILD_SANITIZE: keep the allocator of Debian's (unsanitized) PCL.
add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
