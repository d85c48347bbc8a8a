// gtbuild merge of a sharded build (merge.cpp).
#pragma once

#include <filesystem>

#include "gtbuild/pipeline/build.hpp"

namespace gtbuild {

/// gtbuild merge: the options of the shards' build (configuration, dataset)
/// from shard 0's dataset_stats.json `stats`. Throws InputError(stats) when it
/// is not such a file, ConfigError naming it for a bad configuration.
BuildOptions shard_build_options(const std::filesystem::path& stats, const std::filesystem::path& out);

}  // namespace gtbuild
