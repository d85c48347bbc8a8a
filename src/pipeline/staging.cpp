// The staging directory of an output directory and its commit.
#include <unistd.h>

#include "gtbuild/config/errors.hpp"
#include "gtbuild/io/files.hpp"
#include "staging.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

namespace {
fs::path sibling(const fs::path& dir, const char* kind) {
  return dir.parent_path() / ("." + dir.filename().string() + "." + kind + "." + std::to_string(::getpid()));
}
}  // namespace

StagingDir::StagingDir(const fs::path& out_dir, const std::vector<std::string>& subdirs) : final_dir(out_dir) {
  dir = sibling(out_dir, "staging");
  std::error_code ec;
  fs::remove_all(dir, ec);
  fs::create_directories(dir, ec);
  for (const std::string& s : subdirs)
    if (!ec) fs::create_directories(dir / s, ec);
  if (ec) {
    const fs::path failed = dir;
    const std::string why = ec.message();
    fs::remove_all(dir, ec);
    dir.clear();
    throw OutputError(failed.string(), "cannot create the staging directory: " + why);
  }
}

void StagingDir::commit(bool sync_contents) {
  commit_dir(dir, final_dir, sibling(final_dir, "old"), sync_contents);
  dir.clear();
}

StagingDir::~StagingDir() {
  if (!dir.empty()) {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
}

}  // namespace gtbuild
