// Outputs built in a staging directory and put in place as a whole (staging.cpp).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace gtbuild {

/// The staging directory of one output directory (a sequence's, a sweep
/// point's): ".<name>.staging.<pid>" beside it. The output is built there and
/// put in place as a whole by commit() (commit_dir: the previous output stays
/// under the final name until the swap, so the name is never absent); a
/// staging directory destroyed before commit() is removed, and the previous
/// output stays as it was. Throws OutputError.
struct StagingDir {
  std::filesystem::path final_dir, dir;
  /// `subdirs` are created in it (e.g. "labels").
  explicit StagingDir(const std::filesystem::path& out_dir, const std::vector<std::string>& subdirs = {});
  StagingDir(const StagingDir&) = delete;
  StagingDir& operator=(const StagingDir&) = delete;
  /// `sync_contents` false: every file in it is durable already (commit_dir).
  void commit(bool sync_contents = true);
  ~StagingDir();
};

}  // namespace gtbuild
