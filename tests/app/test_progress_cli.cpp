// The progress line as a user sees it on a terminal (a pseudo-terminal made by
// util-linux's `script`), and --quiet: nothing at all on the terminal.
#include <gtest/gtest.h>

#include "outputs_fixture.hpp"
#include "test_support.hpp"

namespace gtbuild::test {
namespace {

/// `args` of gtbuild run on a pseudo-terminal: everything it wrote there.
RunResult on_terminal(const std::string& args) {
  const std::string cmd = "'" + std::string(GTBUILD_BINARY) + "' " + args;
  return run_command("script -qec " + q(fs::path(cmd)) + " /dev/null < /dev/null");
}

TEST(ProgressCli, TerminalGetsTheProgressLineQuietGetsNothing) {
  if (run_command("command -v script").status != 0) GTEST_SKIP() << "no `script` (util-linux) on this machine";
  TempDir t;
  write_fixture_sequence(t / "data/seq");
  const RunResult loud = on_terminal("build " + q(t / "data") + " --out " + q(t / "out"));
  ASSERT_EQ(loud.status, 0) << loud.output;
  // The final line, rewritten in place (\r ... ESC[K), with the rate: 3 frames.
  EXPECT_NE(loud.output.find("\rgtbuild: 3/3 frames (100%), "), std::string::npos) << loud.output;
  EXPECT_NE(loud.output.find(" frames/s, "), std::string::npos) << loud.output;
  EXPECT_NE(loud.output.find("\033[K"), std::string::npos) << loud.output;
  EXPECT_EQ(loud.output.find("ETA"), std::string::npos) << "the final line has no time left: " << loud.output;

  const RunResult quiet = on_terminal("--quiet build " + q(t / "data") + " --out " + q(t / "out2"));
  ASSERT_EQ(quiet.status, 0) << quiet.output;
  EXPECT_EQ(quiet.output, "");
  EXPECT_TRUE(fs::exists(t / "out2/seq/labels/0002.png"));
}

}  // namespace
}  // namespace gtbuild::test
