// report/ of a build, staged (report.cpp).
#pragma once

#include <filesystem>
#include <memory>

#include "gtbuild/pipeline/build.hpp"
#include "staging.hpp"

namespace gtbuild {

/// report/ of a build in `dir` (OUT or a shard's state directory), written
/// into its staging directory; commit() puts it in place. Throws OutputError.
std::unique_ptr<StagingDir> stage_build_report(const std::filesystem::path& dir, const BuildResult& result,
                                               const BuildOptions& options);

}  // namespace gtbuild
