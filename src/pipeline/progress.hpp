// The progress line of a run on stderr (progress.cpp).
#pragma once

#include <cstdint>
#include <string>

namespace gtbuild {

/// The progress line: frames done of `total`, the share, frames per second and
/// elapsed time; while not `final`, the time left at that rate ("ETA").
std::string progress_line(std::int64_t done, std::int64_t total, double elapsed_seconds, bool final);

/// Progress line on stderr (progress_line): at most twice a second on a
/// terminal, every 10 s in a log; nothing when not enabled (--quiet).
class Progress {
 public:
  Progress(std::int64_t total_frames, bool enabled);
  ~Progress();
  void frame_done();
  void finish();

 private:
  struct State;
  State* state_;
};

}  // namespace gtbuild
