#include "gtbuild/lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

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

OutputLock::OutputLock(const std::filesystem::path& dir, const std::string& name) : file_(dir / name) {
  fd_ = ::open(file_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) throw std::runtime_error(file_.string() + ": cannot create lock file: " + std::strerror(errno));
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const std::string holder = read_all(fd_);
    ::close(fd_);
    fd_ = -1;
    throw LockedError(file_.parent_path().string() + " is being built by another gtbuild (" +
                      (holder.empty() ? std::string("unknown holder") : holder) + "; lock " + file_.string() + ")");
  }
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
