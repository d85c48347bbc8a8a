// Replays every committed fuzz input through its target (fuzz/targets): the
// seed corpus fuzz/corpus/<target>/ and the inputs that once crashed, hung or
// broke a promise, fuzz/regressions/<target>/ (docs/fuzzing.md). Runs in the
// normal suite, not only under the fuzzer; under scripts/sanitize.sh with ASan
// and UBSan as well.
#include <gtest/gtest.h>

#include <algorithm>

#include "targets/fuzz_targets.hpp"
#include "test_support.hpp"

namespace gtbuild::test {
namespace {

const fs::path kFuzzRoot = fs::path(GTBUILD_SOURCE_DIR) / "fuzz";

std::vector<fs::path> inputs(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().filename().string()[0] != '.') out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

void replay(const fuzz::TargetInfo& t, const fs::path& dir, std::size_t& count) {
  for (const fs::path& f : inputs(dir)) {
    const Bytes b = read_file(f);
    SCOPED_TRACE(f.string());
    try {
      t.run(b.data(), b.size());
    } catch (const std::exception& e) {
      ADD_FAILURE() << "fuzz target " << t.name << " on " << f << ": " << e.what();
    }
    ++count;
  }
}

class FuzzInputs : public ::testing::TestWithParam<fuzz::TargetInfo> {};

TEST_P(FuzzInputs, SeedsAndRegressionsPass) {
  const fuzz::TargetInfo& t = GetParam();
  std::size_t seeds = 0, regressions = 0;
  replay(t, kFuzzRoot / "corpus" / t.name, seeds);
  replay(t, kFuzzRoot / "regressions" / t.name, regressions);
  EXPECT_GE(seeds, 1u) << "no seed corpus in fuzz/corpus/" << t.name;
  RecordProperty("regressions", static_cast<int>(regressions));
}

INSTANTIATE_TEST_SUITE_P(Targets, FuzzInputs, ::testing::ValuesIn(fuzz::all_targets()),
                         [](const ::testing::TestParamInfo<fuzz::TargetInfo>& i) { return std::string(i.param.name); });

TEST(FuzzTargets, EveryTargetHasAHarnessAndACorpus) {
  const std::string cmake = slurp(kFuzzRoot / "CMakeLists.txt");
  const std::string script = slurp(fs::path(GTBUILD_SOURCE_DIR) / "scripts" / "fuzz.sh");
  const std::string doc = slurp(fs::path(GTBUILD_SOURCE_DIR) / "docs" / "fuzzing.md");
  // `name` as a word of a list: "( name " ... " name)".
  const auto listed = [](const std::string& text, const std::string& name) {
    for (std::size_t p = text.find(name); p != std::string::npos; p = text.find(name, p + 1)) {
      const char before = p ? text[p - 1] : ' ', after = p + name.size() < text.size() ? text[p + name.size()] : ' ';
      if ((before == ' ' || before == '(') && (after == ' ' || after == ')' || after == '\n')) return true;
    }
    return false;
  };
  for (const fuzz::TargetInfo& t : fuzz::all_targets()) {
    const std::string name = t.name;
    EXPECT_TRUE(listed(cmake, name)) << name << " not built as fuzz_" << name;
    EXPECT_TRUE(listed(script, name)) << name << " not run by scripts/fuzz.sh";
    EXPECT_NE(doc.find("| `" + name + "` |"), std::string::npos) << name << " not in docs/fuzzing.md";
    EXPECT_TRUE(fs::is_directory(kFuzzRoot / "corpus" / t.name)) << t.name;
  }
}

TEST(FuzzTargets, CommittedSeedsAreWhatTheGeneratorWrites) {
  // Inputs added to fuzz/corpus by hand may stay; every generated seed must be committed as generated.
  TempDir tmp;
  const std::string cmd = std::string("'") + GTBUILD_MAKE_BAD_CORPUS + "' --seeds '" + (tmp / "seeds").string() + "'";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(tmp / "seeds")) {
    if (!e.is_regular_file()) continue;
    const fs::path rel = fs::relative(e.path(), tmp / "seeds");
    ++n;
    EXPECT_TRUE(fs::exists(kFuzzRoot / "corpus" / rel) && read_file(kFuzzRoot / "corpus" / rel) == read_file(e.path()))
        << "fuzz/corpus/" << rel.string() << " differs from the generator (run scripts/make-bad-corpus.sh)";
  }
  EXPECT_GE(n, fuzz::all_targets().size());
}

}  // namespace
}  // namespace gtbuild::test
