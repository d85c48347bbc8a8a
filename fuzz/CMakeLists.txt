# libFuzzer harnesses (docs/fuzzing.md): one executable fuzz_<name> per target
# of targets/fuzz_targets.cpp. Configured only with -DGTBUILD_FUZZ=ON and clang
# (flags in fuzz/flags.cmake); scripts/fuzz.sh builds and runs them.
set(GTBUILD_FUZZ_TARGETS edits config_json config_set camera_json image frame pcd stats_json manifest coco shard shard_stats
                          eval sweep_grid masks annotator_coco)
add_custom_target(fuzz_all)
foreach(name IN LISTS GTBUILD_FUZZ_TARGETS)
  add_executable(fuzz_${name} fuzz_main.cpp)
  target_compile_definitions(fuzz_${name} PRIVATE GTBUILD_FUZZ_TARGET=fuzz_${name} GTBUILD_FUZZ_NAME="${name}")
  target_link_libraries(fuzz_${name} PRIVATE gtbuild_fuzz_targets opencv_core TBB::tbb)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  gtbuild_set_warnings(fuzz_${name})
  add_dependencies(fuzz_all fuzz_${name})
endforeach()
