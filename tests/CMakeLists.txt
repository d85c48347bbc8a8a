find_package(GTest REQUIRED)
include(GoogleTest)
# Every tests/unit/test_*.cpp is part of the one test binary.
file(GLOB GTBUILD_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(gtbuild_tests ${GTBUILD_TEST_SOURCES})
target_include_directories(gtbuild_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/support ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(gtbuild_tests PRIVATE gtbuild_pipeline gtbuild_synth gtbuild_fuzz_targets GTest::gtest_main GTest::gmock)
target_link_libraries(gtbuild_tests PRIVATE pcl_io opencv_core)  # read back clouds and meshes (test_outputs)
target_compile_definitions(gtbuild_tests PRIVATE
  GTBUILD_SOURCE_DIR="${CMAKE_SOURCE_DIR}" GTBUILD_BINARY="$<TARGET_FILE:gtbuild>"
  GTBUILD_MAKE_BAD_CORPUS="$<TARGET_FILE:make_bad_corpus>")
add_dependencies(gtbuild_tests gtbuild make_bad_corpus)
gtbuild_set_warnings(gtbuild_tests)
gtest_discover_tests(gtbuild_tests DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT 600)
