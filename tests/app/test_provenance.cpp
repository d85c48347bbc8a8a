// Provenance (issue 10): `gtbuild --version` and the "gtbuild" object of every
// dataset_stats.json name the version, the git commit and the PCL, OpenCV and
// TBB versions the binary was built with. The expected values do not come
// from the binary's compile definitions (cmake/Version.cmake, the libraries'
// CMake packages): the library versions from the headers this test is
// compiled with, the commit and `git describe` from git run now in the source
// tree, or from the environment that cmake/Version.cmake reads (the container
// build has no .git and passes them as build arguments).
#include <gtest/gtest.h>
#include <oneapi/tbb/version.h>
#include <pcl/pcl_config.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <opencv2/core/version.hpp>
#include <regex>
#include <string>
#include <vector>

#include "test_support.hpp"

namespace gtbuild {
namespace {
using json = nlohmann::json;
using test::run_gtbuild;
using test::RunResult;
using test::TempDir;
namespace fs = std::filesystem;

using test::q;

std::string env(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

/// stdout of a shell command, without the trailing newline; "" when it fails.
std::string shell(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen((cmd + " 2>/dev/null").c_str(), "r");
  if (!p) return out;
  std::array<char, 256> buf{};
  std::size_t n;
  while ((n = std::fread(buf.data(), 1, buf.size(), p)) > 0) out.append(buf.data(), n);
  if (::pclose(p) != 0) return "";
  while (!out.empty() && out.back() == '\n') out.pop_back();
  return out;
}

bool has_git() { return fs::exists(fs::path(GTBUILD_SOURCE_DIR) / ".git") && !shell("git --version").empty(); }

std::string git(const std::string& args) { return shell("git -C '" GTBUILD_SOURCE_DIR "' " + args); }

/// The commit the binary must name: the environment wins (as in Version.cmake), then git, else "unknown".
std::string expected_commit() {
  if (!env("GTBUILD_GIT_COMMIT").empty()) return env("GTBUILD_GIT_COMMIT");
  if (has_git()) return git("rev-parse HEAD");
  return "unknown";
}

/// The version the binary must print, as a regular expression.
std::string expected_version_regex() {
  const auto quote = [](const std::string& s) {
    return std::regex_replace(s, std::regex(R"([.^$|()\[\]{}*+?\\])"), R"(\$&)");
  };
  if (!env("GTBUILD_VERSION").empty()) return quote(env("GTBUILD_VERSION"));
  const std::string project = R"([0-9]+\.[0-9]+\.[0-9]+)";
  if (!env("GTBUILD_GIT_DESCRIBE").empty()) return project + R"(\+)" + quote(env("GTBUILD_GIT_DESCRIBE"));
  // "-dirty" is decided when CMake configures (an edit after that does not
  // configure again), so it may or may not be there.
  if (has_git()) return project + R"(\+)" + quote(git("describe --tags --always")) + "(-dirty)?";
  return project;
}

const std::string kPcl = PCL_VERSION_PRETTY;
const std::string kOpenCv = CV_VERSION;
const std::string kTbb = std::to_string(TBB_VERSION_MAJOR) + "." + std::to_string(TBB_VERSION_MINOR) + "." +
                         std::to_string(TBB_VERSION_PATCH);

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::size_t begin = 0;
  while (begin < text.size()) {
    const std::size_t end = text.find('\n', begin);
    out.push_back(text.substr(begin, end == std::string::npos ? std::string::npos : end - begin));
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  return out;
}

TEST(Provenance, LibraryVersionsFromTheHeadersAreKnown) {
  // Guards the expectations below: the header macros give dotted versions.
  EXPECT_TRUE(std::regex_match(kPcl, std::regex(R"(1\.[0-9]+\.[0-9]+)"))) << kPcl;
  EXPECT_TRUE(std::regex_match(kOpenCv, std::regex(R"(4\.[0-9]+\.[0-9]+)"))) << kOpenCv;
  EXPECT_TRUE(std::regex_match(kTbb, std::regex(R"(20[0-9]{2}\.[0-9]+\.[0-9]+)"))) << kTbb;
}

TEST(Provenance, VersionNamesVersionCommitAndLibraries) {
  const RunResult r = run_gtbuild("--version");
  ASSERT_EQ(r.status, 0) << r.output;
  const std::vector<std::string> l = lines(r.output);
  ASSERT_EQ(l.size(), 3u) << r.output;
  const std::string commit = expected_commit();
  if (commit != "unknown") {
    ASSERT_TRUE(std::regex_match(commit, std::regex("[0-9a-f]{40}"))) << commit;
  }
  EXPECT_TRUE(std::regex_match(l[0], std::regex("gtbuild " + expected_version_regex()))) << l[0];
  EXPECT_EQ(l[1], "commit " + commit) << "a binary built from another commit: build again (CMake configures again "
                                         "when HEAD moves)";
  EXPECT_EQ(l[2], "built with PCL " + kPcl + ", OpenCV " + kOpenCv + ", TBB " + kTbb);
}

TEST(Provenance, EveryDatasetStatsNamesTheBuild) {
  TempDir t;
  // Two small sequences: an empty plane at 1.5 m, then a box at 1.2 m on it.
  for (const char* seq : {"a", "b"}) {
    DepthImage empty = test::flat(64, 48, 1.5f), box = empty;
    test::paint(box, 20, 15, 40, 35, 1.2f);
    test::write_sequence(t / "data" / seq, {empty, empty, box});
  }
  const std::string data = q(t / "data"), cfg = " --set GT.minConnectedComponentSize=20 -q";
  const RunResult one = run_gtbuild("build " + data + " --out " + q(t / "one") + cfg);
  ASSERT_EQ(one.status, 0) << one.output;
  for (int i = 0; i < 2; ++i) {
    const RunResult shard =
        run_gtbuild("build " + data + " --out " + q(t / "sharded") + cfg + " --shard " + std::to_string(i) + "/2");
    ASSERT_EQ(shard.status, 0) << shard.output;
  }
  const RunResult merged = run_gtbuild("merge " + q(t / "sharded") + " -q");
  ASSERT_EQ(merged.status, 0) << merged.output;

  const RunResult v = run_gtbuild("--version");
  ASSERT_EQ(v.status, 0) << v.output;
  const std::vector<std::string> l = lines(v.output);
  ASSERT_EQ(l.size(), 3u) << v.output;
  const json expected = {{"version", l[0].substr(std::string("gtbuild ").size())},
                         {"git_commit", expected_commit()},
                         {"pcl", kPcl},
                         {"opencv", kOpenCv},
                         {"tbb", kTbb}};
  int found = 0;
  for (const fs::path& out : {t / "one", t / "sharded"}) {
    for (const auto& e : fs::recursive_directory_iterator(out)) {
      if (e.path().filename() != "dataset_stats.json") continue;
      ++found;
      const json stats = json::parse(test::slurp(e.path()));
      EXPECT_EQ(stats.at("gtbuild"), expected) << e.path();
    }
  }
  // The single build's and the merged one at least (shards may write their own).
  EXPECT_GE(found, 2);
  EXPECT_TRUE(fs::exists(t / "one" / "dataset_stats.json"));
  EXPECT_TRUE(fs::exists(t / "sharded" / "dataset_stats.json"));
}

}  // namespace
}  // namespace gtbuild
