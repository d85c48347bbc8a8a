find_package(GTest REQUIRED)
include(GoogleTest)
add_executable(gtbuild_tests
  unit/test_main.cpp
)
target_link_libraries(gtbuild_tests PRIVATE gtbuild_pipeline GTest::gtest_main GTest::gmock)
gtbuild_set_warnings(gtbuild_tests)
gtest_discover_tests(gtbuild_tests DISCOVERY_TIMEOUT 60)
