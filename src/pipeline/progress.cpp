#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>

#include "progress.hpp"

namespace gtbuild {

namespace {
/// "42 s", "3 min 05 s", "2 h 07 min": whole seconds, rounded up.
std::string duration_text(double seconds) {
  const auto s = static_cast<long long>(std::ceil(seconds));
  char buf[48];
  if (s < 60)
    std::snprintf(buf, sizeof buf, "%lld s", s);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%lld min %02lld s", s / 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%lld h %02lld min", s / 3600, (s % 3600) / 60);
  return buf;
}
}  // namespace

std::string progress_line(std::int64_t done, std::int64_t total, double elapsed_seconds, bool final) {
  const double rate = elapsed_seconds > 0 ? static_cast<double>(done) / elapsed_seconds : 0.0;
  const int pct = total > 0 ? static_cast<int>(100 * done / total) : 100;
  char buf[160];
  std::snprintf(buf, sizeof buf, "gtbuild: %lld/%lld frames (%d%%), %.1f frames/s, %.1f s",
                static_cast<long long>(done), static_cast<long long>(total), pct, rate, elapsed_seconds);
  std::string line = buf;
  // The time left at the rate so far; none before the first frame, nor in the final line.
  if (!final && done > 0 && done < total && rate > 0)
    line += ", ETA " + duration_text(static_cast<double>(total - done) / rate);
  return line;
}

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
    // A terminal's line is rewritten in place: \r, the line, then erase what is
    // left of a longer previous one (ESC [K).
    std::fprintf(stderr, "%s%s%s%s", tty ? "\r" : "", progress_line(done.load(), total, el, final).c_str(),
                 tty ? "\033[K" : "", (tty && !final) ? "" : "\n");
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
