#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <mutex>

#include "pipeline_internal.hpp"

namespace gtbuild {

struct Progress::State {
  std::int64_t total = 0;
  bool enabled = false;
  bool tty = false;
  std::atomic<std::int64_t> done{0};
  std::mutex print;
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last = start;
  bool printed = false;

  void line(bool final) {
    const auto now = std::chrono::steady_clock::now();
    const double el = std::chrono::duration<double>(now - start).count();
    const std::int64_t d = done.load();
    const double rate = el > 0 ? static_cast<double>(d) / el : 0.0;
    const int pct = total > 0 ? static_cast<int>(100 * d / total) : 100;
    std::fprintf(stderr, "%sgtbuild: %lld/%lld frames (%d%%), %.1f frames/s, %.1f s%s", tty ? "\r" : "",
                 static_cast<long long>(d), static_cast<long long>(total), pct, rate, el,
                 (tty && !final) ? "" : "\n");
    std::fflush(stderr);
    printed = true;
    last = now;
  }
};

Progress::Progress(std::int64_t total_frames, bool enabled) : state_(new State) {
  state_->total = total_frames;
  state_->enabled = enabled;
  state_->tty = ::isatty(STDERR_FILENO) != 0;
}

Progress::~Progress() { delete state_; }

void Progress::frame_done() {
  state_->done.fetch_add(1);
  if (!state_->enabled) return;
  std::unique_lock<std::mutex> lock(state_->print, std::try_to_lock);
  if (!lock.owns_lock()) return;
  const auto now = std::chrono::steady_clock::now();
  // Twice a second on a terminal, every 10 s in a log file.
  const double every = state_->tty ? 0.5 : 10.0;
  if (std::chrono::duration<double>(now - state_->last).count() >= every) state_->line(false);
}

void Progress::finish() {
  if (!state_->enabled) return;
  std::lock_guard<std::mutex> lock(state_->print);
  if (state_->printed || state_->tty) state_->line(true);
}

}  // namespace gtbuild
