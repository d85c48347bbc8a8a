// The run log OUT/logs/<time>-<pid>-<what>.jsonl (runlog.cpp).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "gtbuild/pipeline/build.hpp"

namespace gtbuild {

/// The run log OUT/logs/<time>-<pid>-<what>.jsonl: one JSON object per line
/// (start, one event per sequence: built / skipped / failed / removed, end),
/// flushed line by line so that a killed run's log says how far it got.
class RunLog {
 public:
  RunLog(const std::filesystem::path& dir, const std::string& what);
  ~RunLog();
  RunLog(const RunLog&) = delete;
  RunLog& operator=(const RunLog&) = delete;
  void start(const BuildOptions& options, const std::string& interrupted_holder);
  void sequence(const std::string& id, const std::string& status, double seconds, const std::string& reason,
                const std::vector<std::string>& warnings = {});
  void end(const BuildResult& result);
  const std::filesystem::path& path() const { return path_; }

 private:
  void line(const std::string& json_object);
  std::filesystem::path path_;
  struct Impl;
  Impl* impl_;
};

}  // namespace gtbuild
