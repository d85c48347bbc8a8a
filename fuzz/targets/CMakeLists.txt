# The fuzz targets as a library: linked by the libFuzzer harnesses (fuzz/) and
# by the test suite, which replays fuzz/corpus and fuzz/regressions through them.
# parse_shard lives in the app's cmd_build.cpp: compiled in here too.
add_library(gtbuild_fuzz_targets STATIC fuzz_targets.cpp ${CMAKE_SOURCE_DIR}/src/app/cmd_build.cpp
                                        ${CMAKE_SOURCE_DIR}/src/app/cli_common.cpp)
target_include_directories(gtbuild_fuzz_targets PUBLIC ${CMAKE_SOURCE_DIR}/fuzz ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(gtbuild_fuzz_targets PUBLIC gtbuild_pipeline CLI11::CLI11)
gtbuild_set_warnings(gtbuild_fuzz_targets)
gtbuild_precompile(gtbuild_fuzz_targets <CLI/CLI.hpp> <nlohmann/json.hpp> <filesystem> <string> <vector>)
if(GTBUILD_FUZZ)
  gtbuild_fuzz_coverage(gtbuild_fuzz_targets)
endif()
