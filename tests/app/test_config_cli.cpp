// The configuration reference in docs/ is what `gtbuild config --markdown` prints.
#include <gtest/gtest.h>

#include "test_support.hpp"

namespace gtbuild {
namespace {
TEST(Config, DocumentedItemTableIsCurrent) {
  const test::RunResult r = test::run_gtbuild("config --markdown");
  ASSERT_EQ(r.status, 0);
  const std::string doc = test::slurp(std::string(GTBUILD_SOURCE_DIR) + "/docs/configuration.md");
  EXPECT_NE(doc.find(r.output), std::string::npos) << "run scripts/gen-docs.sh to update docs/configuration.md";
}
}  // namespace
}  // namespace gtbuild
