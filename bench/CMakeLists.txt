find_package(benchmark REQUIRED)
# One benchmark program per file bench/bench_*.cpp.
file(GLOB GTBUILD_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${GTBUILD_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/tests/support)
  target_link_libraries(${name} PRIVATE gtbuild_pipeline benchmark::benchmark opencv_core)
  target_compile_definitions(${name} PRIVATE GTBUILD_BINARY="$<TARGET_FILE:gtbuild>" GTBUILD_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtbuild_set_warnings(${name})
  add_dependencies(${name} gtbuild_vccs)  # Cluster.Method vccs loads it (build/lib/gtbuild/)
endforeach()
# bench_png: libspng and OpenCV's imgcodecs against gtbuild's libpng codecs.
find_library(SPNG_LIBRARY spng REQUIRED)
target_link_libraries(bench_png PRIVATE ${SPNG_LIBRARY} opencv_imgcodecs)
add_dependencies(bench_png gtbuild)  # it makes its images with `gtbuild synth` and `gtbuild build`
# BM_VccsPclExtractOnly calls PCL's SupervoxelClustering directly.
target_link_libraries(bench_clustering PRIVATE pcl_segmentation)
