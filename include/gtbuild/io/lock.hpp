// One build at a time per output directory (or per shard of it).
#pragma once

#include <filesystem>
#include <memory>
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
  /// Throws LockedError when held by another process, ConfigError when the
  /// lock file cannot be created. `shared`: a shared lock (flock LOCK_SH),
  /// which other shared holders may hold at the same time; it writes no holder
  /// record and has no previous holder.
  OutputLock(const std::filesystem::path& dir, const std::string& name, bool shared = false);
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

/// The one lock of every writer into an output directory OUT: OUT/.gtbuild.lock.
/// A build, a merge, a sweep (of its OUT and of each of its point
/// directories) and whatever else writes into OUT hold it exclusively; the
/// shards of a sharded build hold it shared, since they run at the same time
/// into one OUT, each writing only its own sequences and OUT/shards/I-of-N,
/// and each holds its own OUT/.gtbuild.shard-I-of-N.lock exclusively. So a
/// full build and a shard, a merge and a shard, or a build into a sweep's
/// point directory and the sweep never run at once: the second fails with
/// LockedError (exit 4) naming the holder.
class WriterLock {
 public:
  /// Exclusive: the only writer into `out`.
  explicit WriterLock(const std::filesystem::path& out);
  /// Shard `shard` ("I-of-N") of a sharded build.
  WriterLock(const std::filesystem::path& out, const std::string& shard);

  /// No other run writes into OUT while this lock is held: leftovers of
  /// killed runs anywhere in OUT are garbage (recover_leftovers).
  bool exclusive() const { return !shard_; }
  /// The previous holder (of the exclusive lock, or of this shard's) was killed or crashed.
  bool interrupted() const { return own().interrupted(); }
  const std::string& previous_holder() const { return own().previous_holder(); }
  /// Mark a clean end (called after the last output is written).
  void release_cleanly() { const_cast<OutputLock&>(own()).release_cleanly(); }

 private:
  const OutputLock& own() const { return shard_ ? *shard_ : *main_; }
  std::unique_ptr<OutputLock> main_;
  std::unique_ptr<OutputLock> shard_;
};

/// The name of the writer lock in OUT.
inline constexpr const char* kWriterLockName = ".gtbuild.lock";
/// The lock of shard "I-of-N" in OUT.
inline std::string shard_lock_name(const std::string& shard) { return ".gtbuild.shard-" + shard + ".lock"; }

/// What OUT/<name> says without taking it: `held` while a process has it
/// locked, and the holder's record, which stays non-empty when that holder was
/// killed or crashed (a clean end empties it). No lock file: not held, no record.
struct LockState {
  bool held = false;
  std::string record;
};
LockState probe_lock(const std::filesystem::path& dir, const std::string& name);

}  // namespace gtbuild
