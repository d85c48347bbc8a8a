#include "gtbuild/io/lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "gtbuild/config/errors.hpp"

namespace gtbuild {

namespace {
std::string read_all(int fd) {
  std::string s;
  char buf[512];
  ::lseek(fd, 0, SEEK_SET);
  ssize_t n;
  while ((n = ::read(fd, buf, sizeof buf)) > 0) s.append(buf, static_cast<std::size_t>(n));
  while (!s.empty() && (s.back() == '\n' || s.back() == '\0')) s.pop_back();
  return s;
}
}  // namespace

namespace {
/// Who holds the writer lock of `dir` when it is taken by shards: "shard I-of-N (record)", ...
std::string shard_holders(const std::filesystem::path& dir) {
  std::string out;
  std::error_code ec;
  for (std::filesystem::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string n = it->path().filename().string();
    const std::string prefix = ".gtbuild.shard-", suffix = ".lock";
    if (n.size() <= prefix.size() + suffix.size() || n.rfind(prefix, 0) != 0 ||
        n.compare(n.size() - suffix.size(), suffix.size(), suffix) != 0)
      continue;
    const LockState st = probe_lock(dir, n);
    if (!st.held) continue;
    out += std::string(out.empty() ? "" : ", ") + "shard " +
           n.substr(prefix.size(), n.size() - prefix.size() - suffix.size()) + ": " +
           (st.record.empty() ? std::string("unknown holder") : st.record);
  }
  return out;
}
}  // namespace

OutputLock::OutputLock(const std::filesystem::path& dir, const std::string& name, bool shared) : file_(dir / name) {
  fd_ = ::open(file_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  // The output directory exists but is not writable: a wrong --out, not a bug (exit 2).
  if (fd_ < 0) throw ConfigError(file_.string() + ": cannot create lock file: " + std::strerror(errno));
  if (::flock(fd_, (shared ? LOCK_SH : LOCK_EX) | LOCK_NB) != 0) {
    std::string holder = read_all(fd_);
    ::close(fd_);
    fd_ = -1;
    // An exclusive lock fails while shards hold it shared: they are the holders, not the record.
    if (!shared) {
      const std::string shards = shard_holders(dir);
      if (!shards.empty()) holder = shards;
    }
    throw LockedError(file_.parent_path().string() + " is being built by another gtbuild (" +
                      (holder.empty() ? std::string("unknown holder") : holder) + "; lock " + file_.string() + ")");
  }
  if (shared) return;  // the record belongs to the exclusive holders
  previous_holder_ = read_all(fd_);
  char host[256] = "unknown";
  ::gethostname(host, sizeof host - 1);
  char when[32];
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::strftime(when, sizeof when, "%Y-%m-%dT%H:%M:%SZ", &tm);
  const std::string me = "pid " + std::to_string(::getpid()) + " on " + host + " since " + when;
  if (::ftruncate(fd_, 0) != 0 || ::pwrite(fd_, me.data(), me.size(), 0) != static_cast<ssize_t>(me.size())) {
    // The lock itself holds; only the holder's record is missing.
  }
}

WriterLock::WriterLock(const std::filesystem::path& out) : main_(std::make_unique<OutputLock>(out, kWriterLockName)) {}

WriterLock::WriterLock(const std::filesystem::path& out, const std::string& shard)
    : main_(std::make_unique<OutputLock>(out, kWriterLockName, true)),
      shard_(std::make_unique<OutputLock>(out, shard_lock_name(shard))) {}

LockState probe_lock(const std::filesystem::path& dir, const std::string& name) {
  LockState state;
  const std::filesystem::path file = dir / name;
  const int fd = ::open(file.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) {
    if (errno == ENOENT) return state;
    throw std::runtime_error(file.string() + ": cannot read lock file: " + std::strerror(errno));
  }
  // A shared lock fails while a run holds the exclusive one; taken, it changes nothing.
  state.held = ::flock(fd, LOCK_SH | LOCK_NB) != 0;
  state.record = read_all(fd);
  ::close(fd);
  return state;
}

void OutputLock::release_cleanly() {
  if (fd_ >= 0 && ::ftruncate(fd_, 0) != 0) {
  }
}

OutputLock::~OutputLock() {
  if (fd_ >= 0) ::close(fd_);  // closing drops the flock
}

}  // namespace gtbuild
