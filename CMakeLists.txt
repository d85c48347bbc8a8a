cmake_minimum_required(VERSION 3.22)
project(gtbuild VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GTBUILD_BUILD_TESTS "Build the test suite" ON)
option(GTBUILD_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(GTBUILD_WERROR "Treat warnings in our code as errors" OFF)
option(GTBUILD_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GTBUILD_FUZZ "Build the libFuzzer harnesses of fuzz/ (clang only; separate build directory)" OFF)

include(cmake/Warnings.cmake)
include(cmake/Precompile.cmake)
include(cmake/Version.cmake)

# Reproducible builds (scripts/repro-check.sh): no absolute source or build
# paths in the binary (the last matching map wins, so a build directory inside
# the tree maps to "build"), deterministic static archives (no timestamps,
# uids or modes, whatever binutils' default), no __DATE__/__TIME__, and the
# version from git (cmake/Version.cmake).
add_compile_options("-ffile-prefix-map=${CMAKE_SOURCE_DIR}=." "-ffile-prefix-map=${CMAKE_BINARY_DIR}=build")
set(CMAKE_CXX_ARCHIVE_CREATE "<CMAKE_AR> qcD <TARGET> <LINK_FLAGS> <OBJECTS>")
set(CMAKE_CXX_ARCHIVE_APPEND "<CMAKE_AR> qD <TARGET> <LINK_FLAGS> <OBJECTS>")
set(CMAKE_CXX_ARCHIVE_FINISH "<CMAKE_RANLIB> -D <TARGET>")
if(GTBUILD_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Eigen switches to its own aligned allocator when it sees __SANITIZE_ADDRESS__;
  # Debian's (unsanitized) PCL frees Eigen-allocated point vectors with free():
  # keep the allocator of the PCL build so that ownership can cross the library.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()
if(GTBUILD_FUZZ)
  include(fuzz/flags.cmake)
endif()

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
# Image and cloud codecs, linked directly (not through OpenCV's imgcodecs and
# PCL's io, which bring GDAL, VTK and ~170 other shared libraries into every
# start of the program: docs/performance.md, "Start-up").
find_package(PNG REQUIRED)    # PNG (src/io/image_io.cpp)
find_package(JPEG REQUIRED)   # JPEG rgb input and the report's thumbnails (libjpeg-turbo)
find_package(liblzf CONFIG REQUIRED)  # LZF of binary_compressed PCD (src/io/pcd_io.cpp, pcd_read.cpp)
find_package(TIFF REQUIRED)   # float depth: libtiff directly (decode_depth_tiff)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)  # plain PNGs' inflate, the overlays' deflate (image_io.cpp)
include(cmake/OpenCVComponents.cmake)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
include(cmake/PCLComponents.cmake)
include(cmake/Rosbag.cmake)

# ---------------------------------------------------------------- core
# The labelling core: images, Algorithm 1, clustering, metrics. No file formats,
# no command line, no environment.
add_library(gtbuild_core STATIC
  src/core/image.cpp
  src/core/filter.cpp
  src/core/changes.cpp
  src/core/labeler.cpp
  src/core/bump.cpp
  src/core/components.cpp
  src/core/clustering/clustering.cpp
  src/core/clustering/pixel.cpp
  src/core/clustering/vccs.cpp
  src/core/clustering/growing.cpp
  src/core/clustering/planar.cpp
  src/core/clustering/multimodal.cpp
  src/core/clustering/roi.cpp
  src/core/normals.cpp
  src/core/noise.cpp
  src/core/refine.cpp
  src/core/descriptor.cpp
  src/core/camera.cpp
  src/core/registration.cpp
  src/core/metrics.cpp
  src/core/segmentation_metrics.cpp
  src/core/amodal.cpp
  src/core/edits.cpp
  src/core/sequence_labeler.cpp
  src/core/module.cpp
)
target_include_directories(gtbuild_core PUBLIC include)
# XXH3 (libxxhash): the content hashes of the manifest and of mask edits.
find_library(XXHASH_LIBRARY xxhash REQUIRED)
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
target_include_directories(gtbuild_core PRIVATE ${XXHASH_INCLUDE_DIR})
target_link_libraries(gtbuild_core PUBLIC TBB::tbb Eigen3::Eigen PRIVATE opencv_core opencv_imgproc ${XXHASH_LIBRARY}
  ${CMAKE_DL_LIBS})
gtbuild_set_warnings(gtbuild_core)

# The VCCS module: pcl::SupervoxelClustering behind one C function
# (src/core/clustering/vccs_module.hpp), loaded by the vccs clusterer with
# dlopen. PCL's segmentation and the libraries it brings cost about 10x the
# start-up of the rest of the program; no process that does not cluster with
# VCCS loads them (docs/performance.md, "Start-up"). In the build tree it is
# build/lib/gtbuild/gtbuild-vccs.so, installed PREFIX/lib/gtbuild/.
add_library(gtbuild_vccs MODULE src/core/clustering/vccs_module.cpp)
set_target_properties(gtbuild_vccs PROPERTIES PREFIX "" OUTPUT_NAME gtbuild-vccs
  LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/gtbuild
  CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_link_libraries(gtbuild_vccs PRIVATE pcl_segmentation)
# Every symbol resolved at link time: a module that dlopen fails on at run time
# is caught by the build. Not in the sanitizer trees: there the ASan runtime is
# the executable's, and a shared object's references to it stay undefined until
# it is loaded (clang: "undefined reference to __asan_report_store16").
if(NOT GTBUILD_FUZZ AND NOT GTBUILD_SANITIZE)
  target_link_options(gtbuild_vccs PRIVATE -Wl,--no-undefined)
endif()
gtbuild_set_warnings(gtbuild_vccs)

# ---------------------------------------------------------------- config
add_library(gtbuild_config STATIC src/config/config_io.cpp)
target_link_libraries(gtbuild_config PUBLIC gtbuild_core PRIVATE nlohmann_json::nlohmann_json)
gtbuild_set_warnings(gtbuild_config)

# ---------------------------------------------------------------- io
add_library(gtbuild_io STATIC
  src/io/files.cpp
  src/io/image_io.cpp
  src/io/pcd_io.cpp
  src/io/pcd_read.cpp
  src/io/dataset.cpp
  src/io/frame_loader.cpp
  src/io/lock.cpp
  src/io/safe_paths.cpp
  src/io/edits_io.cpp
  src/io/rle.cpp
  src/io/ply_io.cpp
  src/io/ocid_io.cpp
)
target_link_libraries(gtbuild_io PUBLIC gtbuild_core gtbuild_config
  PRIVATE PNG::PNG JPEG::JPEG TIFF::TIFF liblzf::liblzf PkgConfig::LIBDEFLATE nlohmann_json::nlohmann_json)
target_sources(gtbuild_io PRIVATE src/io/bag_client.cpp)  # ROS bags through the bag module below
gtbuild_set_warnings(gtbuild_io)

# The bag module (src/io/bag_module.hpp): ROS 1 bag input through
# rosbag_storage (cmake/Rosbag.cmake), the one file that includes ROS headers.
# rosbag_storage brings Boost, class_loader and the Python runtime: about 25
# shared libraries that no process without a bag loads. Built with
# GTBUILD_ROSBAG=ON (scripts/build.sh); build/lib/gtbuild/gtbuild-bag.so,
# installed PREFIX/lib/gtbuild/. camera.cpp is compiled into it too (the
# cameras of a bag are validated there).
if(GTBUILD_ROSBAG)
  add_library(gtbuild_bag MODULE src/io/bag.cpp src/core/camera.cpp)
  set_target_properties(gtbuild_bag PROPERTIES PREFIX "" OUTPUT_NAME gtbuild-bag
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/gtbuild
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
  target_include_directories(gtbuild_bag PRIVATE include)
  target_link_libraries(gtbuild_bag PRIVATE gtbuild_rosbag Eigen3::Eigen)
  if(NOT GTBUILD_FUZZ AND NOT GTBUILD_SANITIZE)
    target_link_options(gtbuild_bag PRIVATE -Wl,--no-undefined)
  endif()
  gtbuild_set_warnings(gtbuild_bag)
endif()

# ---------------------------------------------------------------- pipeline
add_library(gtbuild_pipeline STATIC
  src/pipeline/run.cpp
  src/pipeline/build.cpp
  src/pipeline/sequence_writer.cpp
  src/pipeline/staging.cpp
  src/pipeline/sweep.cpp
  src/pipeline/sweep_grid.cpp
  src/pipeline/sweep_work.cpp
  src/pipeline/sweep_summary.cpp
  src/pipeline/overlay.cpp
  src/pipeline/stats_json.cpp
  src/pipeline/progress.cpp
  src/pipeline/process.cpp
  src/pipeline/provenance.cpp
  src/pipeline/manifest.cpp
  src/pipeline/runlog.cpp
  src/pipeline/merge.cpp
  src/pipeline/evaluate.cpp
  src/pipeline/evaluate_field.cpp
  src/pipeline/edit_stage.cpp
  src/pipeline/coco.cpp
  src/pipeline/report.cpp
  src/pipeline/report_sections.cpp
  src/pipeline/report_svg.cpp
  src/pipeline/report_sweep.cpp
  src/pipeline/review.cpp
  src/pipeline/corrections.cpp
)
# minizip (zlib only): `gtbuild edits import` reads CVAT's zip download.
find_library(MINIZIP_LIBRARY minizip REQUIRED)
find_path(MINIZIP_INCLUDE_DIR minizip/unzip.h REQUIRED)
target_link_libraries(gtbuild_pipeline PUBLIC gtbuild_core gtbuild_io gtbuild_config
  PRIVATE nlohmann_json::nlohmann_json TBB::tbb ${XXHASH_LIBRARY} ${MINIZIP_LIBRARY} opencv_core opencv_imgproc)
target_include_directories(gtbuild_pipeline PRIVATE ${XXHASH_INCLUDE_DIR} ${MINIZIP_INCLUDE_DIR})
# The version strings on one small file only: a commit changes the commit hash,
# and definitions on the whole library recompiled all of it (and its PCH).
set_source_files_properties(src/pipeline/provenance.cpp PROPERTIES COMPILE_DEFINITIONS
  "GTBUILD_VERSION=\"${GTBUILD_VERSION_STRING}\";GTBUILD_GIT_COMMIT=\"${GTBUILD_GIT_COMMIT}\";GTBUILD_PCL_VERSION=\"${PCL_VERSION}\";GTBUILD_OPENCV_VERSION=\"${OpenCV_VERSION}\";GTBUILD_TBB_VERSION=\"${TBB_VERSION}\""
  SKIP_PRECOMPILE_HEADERS ON)
gtbuild_set_warnings(gtbuild_pipeline)
gtbuild_precompile(gtbuild_pipeline <nlohmann/json.hpp> <algorithm> <filesystem> <map> <set> <sstream> <string> <vector>)

# ---------------------------------------------------------------- synth
# Synthetic acquisition sequences with exact reference labels (docs/synthetic.md).
add_library(gtbuild_synth STATIC
  src/synth/geometry.cpp
  src/synth/texture.cpp
  src/synth/render.cpp
  src/synth/sensor.cpp
  src/synth/scene.cpp
  src/synth/corpus.cpp
)
target_link_libraries(gtbuild_synth PUBLIC gtbuild_core gtbuild_io PRIVATE nlohmann_json::nlohmann_json TBB::tbb)
gtbuild_set_warnings(gtbuild_synth)

# ---------------------------------------------------------------- app
add_executable(gtbuild
  src/app/main.cpp
  src/app/cli_common.cpp
  src/app/cmd_build.cpp
  src/app/cmd_config.cpp
  src/app/cmd_eval.cpp
  src/app/cmd_edits.cpp
  src/app/cmd_export.cpp
  src/app/cmd_synth.cpp
  src/app/cmd_sweep.cpp
)
target_link_libraries(gtbuild PRIVATE gtbuild_pipeline gtbuild_synth CLI11::CLI11 nlohmann_json::nlohmann_json opencv_core TBB::tbb)
gtbuild_set_warnings(gtbuild)
gtbuild_precompile(gtbuild <CLI/CLI.hpp> <filesystem> <string> <vector>)
add_dependencies(gtbuild gtbuild_vccs)  # building gtbuild builds the program: binary and module
if(GTBUILD_ROSBAG)
  add_dependencies(gtbuild gtbuild_bag)  # and the bag module
endif()
install(TARGETS gtbuild RUNTIME DESTINATION bin)
install(TARGETS gtbuild_vccs LIBRARY DESTINATION lib/gtbuild)
if(GTBUILD_ROSBAG)
  install(TARGETS gtbuild_bag LIBRARY DESTINATION lib/gtbuild)
endif()
install(DIRECTORY configs/ DESTINATION share/gtbuild/configs)

if(GTBUILD_FUZZ)
  # The fuzzed code (fuzz/flags.cmake); fuzz/targets adds its own target.
  gtbuild_fuzz_coverage(gtbuild_config gtbuild_io gtbuild_pipeline)
  # Of the core, what the harnesses reach with their inputs: the edit checks (edits), the burst
  # filter's checks (frame), the metrics and amodal account (eval), images and cameras (all).
  set_source_files_properties(src/core/edits.cpp src/core/filter.cpp src/core/metrics.cpp
    src/core/segmentation_metrics.cpp src/core/amodal.cpp src/core/image.cpp src/core/camera.cpp
    PROPERTIES COMPILE_OPTIONS -fsanitize=fuzzer-no-link)
endif()
if(GTBUILD_BUILD_TESTS OR GTBUILD_FUZZ)
  add_subdirectory(fuzz/targets)  # the fuzz targets; the test suite replays their corpus and regressions
endif()
if(GTBUILD_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tools)  # make_bad_corpus: the bad-input corpus and the fuzz seeds
  add_subdirectory(tests)
endif()
if(GTBUILD_FUZZ)
  add_subdirectory(fuzz)
endif()
if(GTBUILD_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
