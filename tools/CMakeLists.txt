# make_bad_corpus: writes tests/data/bad (scripts/make-bad-corpus.sh) and the
# fuzz seed corpus fuzz/corpus; the test suite checks both trees are what it writes.
add_executable(make_bad_corpus make_bad_corpus.cpp)
target_link_libraries(make_bad_corpus PRIVATE gtbuild_io opencv_core opencv_imgcodecs nlohmann_json::nlohmann_json)
gtbuild_set_warnings(make_bad_corpus)

# noise_stats: frame-difference statistics of static scene pairs per depth band,
# the calibration of the noise model (docs/noise.md).
add_executable(noise_stats noise_stats.cpp)
target_link_libraries(noise_stats PRIVATE gtbuild_io gtbuild_synth opencv_core opencv_imgcodecs)
gtbuild_set_warnings(noise_stats)

# vote_analysis: where a new object's pixels go under cluster voting (docs/quality.md).
add_executable(vote_analysis vote_analysis.cpp)
target_link_libraries(vote_analysis PRIVATE gtbuild_io)
gtbuild_set_warnings(vote_analysis)
