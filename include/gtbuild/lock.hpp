// One build at a time per output directory (or per shard of it).
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

namespace gtbuild {

/// Another run holds the lock: the message says who (pid, host, start).
class LockedError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// An advisory lock (flock) on OUT/<name>. The kernel drops it when the holder
/// dies, so a lock left by a killed run is simply taken over; the file keeps
/// the holder's pid, host and start time for the message of a second run, and
/// `interrupted()` says that the previous holder did not finish cleanly.
class OutputLock {
 public:
  /// Throws LockedError when held by another process, std::runtime_error when
  /// the lock file cannot be created.
  OutputLock(const std::filesystem::path& dir, const std::string& name);
  ~OutputLock();
  OutputLock(const OutputLock&) = delete;
  OutputLock& operator=(const OutputLock&) = delete;

  /// The previous holder was killed or crashed (its record was still there).
  bool interrupted() const { return !previous_holder_.empty(); }
  const std::string& previous_holder() const { return previous_holder_; }
  /// Mark a clean end (called after the last output is written).
  void release_cleanly();

 private:
  int fd_ = -1;
  std::filesystem::path file_;
  std::string previous_holder_;
};

/// What OUT/<name> says without taking it: `held` while a process has it
/// locked, and the holder's record, which stays non-empty when that holder was
/// killed or crashed (a clean end empties it). No lock file: not held, no record.
struct LockState {
  bool held = false;
  std::string record;
};
LockState probe_lock(const std::filesystem::path& dir, const std::string& name);

}  // namespace gtbuild
