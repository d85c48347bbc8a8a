find_package(benchmark REQUIRED)

# Clustering speed per frame (issue 4): pixel, vccs, planar, multimodal; normals alone.
add_executable(bench_clustering bench_clustering.cpp)
target_include_directories(bench_clustering PRIVATE ${CMAKE_SOURCE_DIR}/tests/support)
target_link_libraries(bench_clustering PRIVATE gtbuild_io gtbuild_core benchmark::benchmark TBB::tbb)
target_compile_definitions(bench_clustering PRIVATE GTBUILD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
gtbuild_set_warnings(bench_clustering)
