# make_bad_corpus: writes tests/data/bad (scripts/make-bad-corpus.sh) and the
# fuzz seed corpus fuzz/corpus; the test suite checks both trees are what it writes.
add_executable(make_bad_corpus make_bad_corpus.cpp)
target_link_libraries(make_bad_corpus PRIVATE gtbuild_io opencv_core opencv_imgcodecs nlohmann_json::nlohmann_json)
gtbuild_set_warnings(make_bad_corpus)
