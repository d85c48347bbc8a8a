// The names gtbuild writes, renames or removes below an output directory
// (issue 24, include/gtbuild/io/safe_paths.hpp), in-process: every kind of bad
// name is refused with its reason, links on the way out of OUT are refused,
// and inputs and outputs may not overlap in either direction. The processes
// that take these names from a manifest: tests/app/test_fault_paths.cpp.
#include <gtest/gtest.h>

#include <stdexcept>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/safe_paths.hpp"
#include "test_support.hpp"

namespace gtbuild {
namespace {

using test::TempDir;
using test::write_text;
namespace fs = std::filesystem;

TEST(SafePaths, RelativeNames) {
  for (const char* good : {"seqA", "group/seqC", "a/b/c", "x..y", "name.with.dots"})
    EXPECT_EQ(relative_name_problem(good), "") << good;
  const std::pair<std::string, std::string> bad[] = {
      {"", "is empty"},
      {"/abs/path", "is an absolute path"},
      {".", "has a '.' component"},
      {"a/./b", "has a '.' component"},
      {"..", "has a '..' component"},
      {"../victim", "has a '..' component"},
      {"a/../../b", "has a '..' component"},
      {"a//b", "has an empty component"},
      {"a/", "has an empty component"},
      {".hidden", "has a hidden component '.hidden'"},
      {"g/.seqA.staging.12", "has a hidden component '.seqA.staging.12'"},
      {std::string("a\nb"), "holds a control character"},
      {std::string("a\0b", 3), "holds a control character"},
  };
  for (const auto& [name, why] : bad) {
    const std::string problem = relative_name_problem(name);
    EXPECT_EQ(problem.rfind(why, 0), 0u) << "'" << name << "': " << problem;
  }
}

TEST(SafePaths, OwnNames) {
  EXPECT_EQ(own_name_of("report"), "report");
  EXPECT_EQ(own_name_of("logs/x"), "logs");
  EXPECT_EQ(own_name_of("coco.json"), "coco.json");
  EXPECT_EQ(own_name_of("reports"), "");
  EXPECT_EQ(own_name_of("group/report"), "");  // OUT/group/report is no name of OUT itself
}

TEST(SafePaths, PathBelowRefusesLinksOnTheWay) {
  TempDir t;
  const fs::path out = t / "out";
  fs::create_directories(out / "group");
  fs::create_directories(t / "elsewhere");
  fs::create_directory_symlink(t / "elsewhere", out / "link");
  write_text(out / "file", "x");
  EXPECT_EQ(path_below(out, "group/seqA"), out / "group" / "seqA");
  EXPECT_EQ(path_below(out, "new/deeper/seqA"), out / "new" / "deeper" / "seqA");  // created later: real directories
  EXPECT_EQ(path_below(out, "link"), out / "link");  // the last component: replaced, never followed
  try {
    path_below(out, "link/seqA");
    FAIL() << "a link on the way";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("link: a symbolic link in the output directory"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(path_below(out, "file/seqA"), std::invalid_argument);
  EXPECT_THROW(path_below(out, "../elsewhere"), std::invalid_argument);
}

TEST(SafePaths, InputsAndOutputsApart) {
  TempDir t;
  fs::create_directories(t / "data" / "seq");
  fs::create_directories(t / "out");
  fs::create_directory_symlink(t / "data", t / "alias");
  EXPECT_NO_THROW(require_apart(t / "out", "--out", t / "data", "the dataset"));
  EXPECT_NO_THROW(require_apart(t / "data2", "--out", t / "data", "the dataset"));  // a prefix is not a parent
  EXPECT_THROW(require_apart(t / "data", "--out", t / "data", "the dataset"), ConfigError);
  EXPECT_THROW(require_apart(t / "data" / "seq" / "out", "--out", t / "data", "the dataset"), ConfigError);
  EXPECT_THROW(require_apart(t / "alias" / "new", "--out", t / "data", "the dataset"), ConfigError);
  EXPECT_THROW(require_apart(t / "out", "--out", t / "out" / "report", "the dataset"), ConfigError);
  EXPECT_THROW(require_apart(t.path(), "--out", t / "alias" / "seq", "the dataset"), ConfigError);
}

}  // namespace
}  // namespace gtbuild
