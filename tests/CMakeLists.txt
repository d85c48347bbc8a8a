find_package(GTest REQUIRED)
include(GoogleTest)

# The tests mirror src/: one test program per layer, each linking only its
# layer (so a change to one layer relinks and reruns little; docs/ci.md):
#
#   tests/core      gtbuild_core_tests      label unit         the labelling core, on images in memory
#   tests/config    gtbuild_config_tests    label unit         configuration items, files, validation
#   tests/io        gtbuild_io_tests        label unit         dataset discovery, PNG/PCD/edit files
#   tests/synth     gtbuild_synth_tests     label unit         the synthetic generator
#   tests/pipeline  gtbuild_pipeline_tests  label pipeline     builds, outputs, report, evaluation in-process
#   tests/app       gtbuild_app_tests       label integration  the gtbuild program run as a user runs it
#
# Tests that take seconds even in a release build also carry the label slow.
# `scripts/dev.sh` builds the unit programs and runs `ctest -L unit`;
# scripts/test.sh (CI) runs every label.

# Per-test time limit [s]. The clang tree (scripts/lib/clang-tree.sh) raises it:
# sanitized code runs about ten times slower, and a timeout there is no finding.
set(GTBUILD_TEST_TIMEOUT 600 CACHE STRING "ctest time limit of each test [s]")

add_library(gtbuild_test_support INTERFACE)
target_include_directories(gtbuild_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/support ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(gtbuild_test_support INTERFACE GTest::gtest_main GTest::gmock)
# Test code is compiled at -O1: the code under test is in the libraries, built
# with the build type's flags; GoogleTest's macro-generated code at -O3 costs a
# third more compile time for nothing (docs/ci.md).
target_compile_options(gtbuild_test_support INTERFACE $<$<NOT:$<CONFIG:Debug>>:-O1>)
target_compile_definitions(gtbuild_test_support INTERFACE
  GTBUILD_SOURCE_DIR="${CMAKE_SOURCE_DIR}" GTBUILD_BINARY="$<TARGET_FILE:gtbuild>"
  GTBUILD_MAKE_BAD_CORPUS="$<TARGET_FILE:make_bad_corpus>")
# ROS bag input (cmake/Rosbag.cmake): the bag tests write their bags with the
# same library (tests/support/bag_writer.hpp); without it they test the refusal.
if(GTBUILD_ROSBAG)
  target_compile_definitions(gtbuild_test_support INTERFACE GTBUILD_ROSBAG=1)
  target_link_libraries(gtbuild_test_support INTERFACE gtbuild_rosbag)
endif()

# gtbuild_add_test_program(<folder> LABEL <label> LIBS <libs...> [DEPENDS <targets...>] [SLOW <gtest patterns...>])
# Every tests/<folder>/*.cpp goes into gtbuild_<folder>_tests.
function(gtbuild_add_test_program folder)
  cmake_parse_arguments(ARG "" "LABEL" "LIBS;DEPENDS;SLOW" ${ARGN})
  set(target gtbuild_${folder}_tests)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  add_executable(${target} ${sources})
  target_link_libraries(${target} PRIVATE gtbuild_test_support ${ARG_LIBS})
  if(GTBUILD_PCH)
    target_precompile_headers(${target} REUSE_FROM gtbuild_test_pch)
  endif()
  if(ARG_DEPENDS)
    add_dependencies(${target} ${ARG_DEPENDS})
  endif()
  gtbuild_set_warnings(${target})
  if(ARG_SLOW)
    # LABELS cannot carry a list through gtest_discover_tests: the slow tests
    # are discovered into a list that an include file of ours labels at ctest
    # time; a high COST makes ctest start them first (no long tail at -j2).
    list(JOIN ARG_SLOW ":" slow)
    gtest_discover_tests(${target} TEST_FILTER "-${slow}" DISCOVERY_TIMEOUT 120
                         PROPERTIES TIMEOUT ${GTBUILD_TEST_TIMEOUT} LABELS "${ARG_LABEL}")
    gtest_discover_tests(${target} TEST_FILTER "${slow}" DISCOVERY_TIMEOUT 120 TEST_LIST ${target}_slow
                         PROPERTIES TIMEOUT ${GTBUILD_TEST_TIMEOUT} LABELS "${ARG_LABEL}")
    set(labels_file ${CMAKE_CURRENT_BINARY_DIR}/${target}_slow_labels.cmake)
    file(WRITE ${labels_file} "foreach(t IN LISTS ${target}_slow)\n"
                              "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${ARG_LABEL};slow\" COST 1000)\n"
                              "endforeach()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${labels_file})
  else()
    gtest_discover_tests(${target} DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT ${GTBUILD_TEST_TIMEOUT} LABELS "${ARG_LABEL}")
  endif()
endfunction()

# One precompiled header for every test program: GoogleTest and the standard
# library headers nearly every test file includes (docs/ci.md, compile time).
add_library(gtbuild_test_pch OBJECT ${CMAKE_CURRENT_SOURCE_DIR}/support/pch_anchor.cpp)
target_link_libraries(gtbuild_test_pch PRIVATE gtbuild_test_support gtbuild_core)
gtbuild_precompile(gtbuild_test_pch
  <gtest/gtest.h> <algorithm> <cmath> <cstdint> <filesystem> <functional> <map> <memory> <optional> <set>
  <sstream> <string> <vector>)
gtbuild_set_warnings(gtbuild_test_pch)

# The layers in the includes (tests/layers.cmake): each public header in the
# folder of its library, include/gtbuild/<layer>/, and no layer including the
# headers of one above it. Runs no compiler: under a second.
add_test(NAME layers.includes COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/layers.cmake)
set_tests_properties(layers.includes PROPERTIES LABELS unit TIMEOUT 60)

gtbuild_add_test_program(core LABEL unit LIBS gtbuild_core gtbuild_config gtbuild_io opencv_core opencv_imgproc)  # OpenCV: the components' reference
gtbuild_add_test_program(config LABEL unit LIBS gtbuild_config gtbuild_io)
# The references of gtbuild's codecs: PCL's PCD reader and writer, OpenCV's
# imgcodecs; libpng, libjpeg, libtiff and liblzf make test files of every layout.
gtbuild_add_test_program(io LABEL unit
  LIBS gtbuild_io pcl_io opencv_core opencv_imgcodecs PNG::PNG JPEG::JPEG TIFF::TIFF liblzf::liblzf)
gtbuild_add_test_program(synth LABEL unit LIBS gtbuild_synth
  SLOW "SynthNoise.BurstMeansAreQuieterThanSingleFrames")
gtbuild_add_test_program(pipeline LABEL pipeline
  LIBS gtbuild_pipeline gtbuild_synth pcl_io opencv_core  # read back clouds and meshes (test_outputs)
  DEPENDS gtbuild
  SLOW "ReportBrowser.*")
gtbuild_add_test_program(app LABEL integration
  LIBS gtbuild_pipeline gtbuild_synth gtbuild_fuzz_targets pcl_io opencv_core  # provenance: the versions linked
  DEPENDS gtbuild make_bad_corpus
  SLOW "Nightly.KilledBuilds*" "Methods/QualityFloor.*" "Sweep.EveryPointIsByteIdenticalToASeparateBuild"
       "NightlyMerge.*" "SynthCorpus.GtbuildBuildsTheGeneratedCorpus" "Nightly.ShardArguments"
       "FaultCrash.AKillAtAnyCommitPoint*" "FaultCrash.RacingFullAndShardBuildsNeverCollide"
       "Erosion.*" "RealFixtures.*" "MotionCheck.*")  # issue 18: builds of 640x480 sequences and the real fixtures

# pytest (labels integration, slow): the Python loader of python/ on a corpus that the
# gtbuild binary builds (python/tests/run_pytest.sh). Slow because it synthesizes three
# 640x480 sequences (the OCID loader's fixed size) and builds them twice (with and without
# the OCID layout): about 12 s of CPU in a release build (1 min wall at a load of 17).
# Debian's python3, which has python3-numpy, python3-opencv and python3-pytest
# (scripts/install-deps.sh). Not in the sanitizer tree: it tests Python code, and the
# binary's builds and outputs run under the sanitizers in the app and pipeline tests.
if(NOT GTBUILD_SANITIZE AND NOT GTBUILD_FUZZ)  # neither sanitizer tree (the clang one is GTBUILD_FUZZ)
  find_program(GTBUILD_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
  if(NOT GTBUILD_PYTHON3)
    find_program(GTBUILD_PYTHON3 python3)
  endif()
  if(NOT GTBUILD_PYTHON3)
    set(GTBUILD_PYTHON3 python3)  # the test fails, saying what to install
  endif()
  add_test(NAME python.pytest
           COMMAND bash ${CMAKE_SOURCE_DIR}/python/tests/run_pytest.sh $<TARGET_FILE:gtbuild> ${GTBUILD_PYTHON3}
                   ${CMAKE_CURRENT_BINARY_DIR}/pytest-corpus)
  set_tests_properties(python.pytest PROPERTIES LABELS "integration;slow" TIMEOUT ${GTBUILD_TEST_TIMEOUT} COST 1000)
endif()
