#include "gtbuild/io/files.hpp"

#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include "gtbuild/config/errors.hpp"

namespace gtbuild {
namespace fs = std::filesystem;

namespace {
/// What a non-regular file is, for the message.
const char* file_kind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO";
  if (S_ISSOCK(mode)) return "a socket";
  if (S_ISCHR(mode) || S_ISBLK(mode)) return "a device";
  return "not a plain file";
}
}  // namespace

namespace {
/// An open regular file, closed on scope exit. Throws InputError naming the
/// path when it cannot be opened or is not a regular file.
struct RegularFile {
  int fd = -1;
  struct stat st {};
  explicit RegularFile(const fs::path& path) {
    // O_NONBLOCK: opening a FIFO must not wait for a writer (a hang of the whole
    // build); it is refused below like every file that is not a regular one.
    fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
    if (fd < 0) throw InputError(path.string(), std::string("cannot open: ") + std::strerror(errno));
    if (::fstat(fd, &st) != 0) {
      const int e = errno;
      ::close(fd);
      throw InputError(path.string(), std::string("cannot stat: ") + std::strerror(e));
    }
    // A directory's "size" (lseek SEEK_END) can be 2^63: never trust it as a length.
    if (!S_ISREG(st.st_mode)) {
      ::close(fd);
      throw InputError(path.string(), std::string("not a regular file (") + file_kind(st.st_mode) + ")");
    }
  }
  ~RegularFile() { ::close(fd); }
  RegularFile(const RegularFile&) = delete;
  RegularFile& operator=(const RegularFile&) = delete;
};
}  // namespace

void read_file_in_pieces(const fs::path& path, const std::function<void(const std::uint8_t*, std::size_t)>& piece) {
  const RegularFile file(path);
  std::vector<std::uint8_t> buf(std::size_t{1} << 20);
  for (;;) {
    const ssize_t n = ::read(file.fd, buf.data(), buf.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw InputError(path.string(), std::string("read error: ") + std::strerror(errno));
    if (n == 0) return;
    piece(buf.data(), static_cast<std::size_t>(n));
  }
}

Bytes read_file(const fs::path& path) {
  const RegularFile file(path);
  const int fd = file.fd;
  const struct stat& st = file.st;
  Bytes out;
  // No input gtbuild reads whole (a frame, a JSON file) comes near this; a
  // damaged or sparse file of that size would exhaust memory before any
  // format check could refuse it.
  if (static_cast<std::uintmax_t>(st.st_size) > kMaxInputFileBytes)
    throw InputError(path.string(), "a file of " + std::to_string(st.st_size) + " bytes, more than the " +
                                        std::to_string(kMaxInputFileBytes >> 30) + " GiB an input file may have");
  out.resize(static_cast<std::size_t>(st.st_size));
  std::size_t done = 0;
  while (done < out.size()) {
    const ssize_t n = ::read(fd, out.data() + done, out.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw InputError(path.string(), std::string("read error: ") + std::strerror(errno));
    }
    if (n == 0) break;  // shrank while reading
    done += static_cast<std::size_t>(n);
  }
  out.resize(done);
  return out;
}

std::string read_text_file(const fs::path& path) {
  const Bytes b = read_file(path);
  return std::string(b.begin(), b.end());
}

namespace {

/// GTBUILD_TEST_ENOSPC: this write fails as on a full disk.
bool injected_enospc(const fs::path& path) {
  const char* text = std::getenv("GTBUILD_TEST_ENOSPC");
  return text && *text && path.string().find(text) != std::string::npos;
}

/// Write all of `data` to `fd`. false with errno set on failure.
bool write_all(int fd, const void* data, std::size_t size) {
  const auto* p = static_cast<const std::uint8_t*>(data);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, p + done, size - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    done += static_cast<std::size_t>(n);
  }
  return true;
}

std::string temporary_name(const fs::path& path) {
  return ".tmp." + path.filename().string() + "." + std::to_string(::getpid()) + "." +
         std::to_string(std::hash<std::thread::id>{}(std::this_thread::get_id()));
}

/// Write `data` to the new file `tmp` (durably for Sync::full). Throws
/// OutputError naming `path`; `tmp` is gone then.
void write_temporary(const fs::path& tmp, const fs::path& path, const void* data, std::size_t size, Sync sync) {
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw OutputError(path.string(), std::string("cannot create: ") + std::strerror(errno));
  int err = 0;
  if (!write_all(fd, data, size))
    err = errno;
  else if (injected_enospc(path))
    err = ENOSPC;
  else if (sync == Sync::full && ::fsync(fd) != 0)
    err = errno;
  else if (sync == Sync::writeback)
    ::sync_file_range(fd, 0, 0, SYNC_FILE_RANGE_WRITE);  // a hint: sync_tree waits for it
  if (::close(fd) != 0 && err == 0) err = errno;
  if (err != 0) {
    ::unlink(tmp.c_str());
    throw OutputError(path.string(), std::string("write error: ") + std::strerror(err));
  }
}

void fsync_path(const fs::path& p, int flags) {
  const int fd = ::open(p.c_str(), flags | O_CLOEXEC);
  if (fd < 0) throw OutputError(p.string(), std::string("cannot open to sync: ") + std::strerror(errno));
  const int r = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  // EINVAL: a file system without fsync of directories; nothing to wait for.
  if (r != 0 && err != EINVAL) throw OutputError(p.string(), std::string("cannot sync: ") + std::strerror(err));
}

void atomic_write(const fs::path& path, const void* data, std::size_t size, Sync sync, bool create_parent) {
  std::error_code ec;
  if (create_parent && path.has_parent_path()) fs::create_directories(path.parent_path(), ec);
  // Unique temporary name beside the target (same file system: rename is atomic).
  const fs::path tmp = path.parent_path() / temporary_name(path);
  write_temporary(tmp, path, data, size, sync);
  fault_point("file-written", path);
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw OutputError(path.string(), std::string("cannot rename into place: ") + std::strerror(err));
  }
  if (sync == Sync::full) sync_dir(path.has_parent_path() ? path.parent_path() : fs::path("."));
}

}  // namespace

namespace {
/// Whether the hook `variable` ("<point>" or "<point>@<text>") names `point` for `path`.
bool hook_matches(const char* variable, const char* point, const fs::path& path) {
  const char* spec = std::getenv(variable);
  if (!spec || !*spec) return false;
  const std::string s = spec;
  const std::size_t at = s.find('@');
  if (s.substr(0, at) != point) return false;
  return at == std::string::npos || path.string().find(s.substr(at + 1)) != std::string::npos;
}
}  // namespace

void fault_point(const char* point, const fs::path& path) {
  if (hook_matches("GTBUILD_TEST_STOP_AT", point, path)) ::kill(::getpid(), SIGSTOP);
  if (hook_matches("GTBUILD_TEST_KILL_AT", point, path)) ::kill(::getpid(), SIGKILL);
}

void write_file_atomic(const fs::path& path, const void* data, std::size_t size, Sync sync) {
  atomic_write(path, data, size, sync, true);
}

void sync_dir(const fs::path& dir) { fsync_path(dir, O_RDONLY | O_DIRECTORY); }

void sync_tree(const fs::path& dir) {
  std::error_code ec;
  std::vector<fs::path> dirs{dir}, files;
  for (fs::recursive_directory_iterator it(dir, ec), end; it != end; it.increment(ec)) {
    if (ec) break;
    if (it->is_symlink(ec)) continue;
    if (it->is_directory(ec))
      dirs.push_back(it->path());
    else if (it->is_regular_file(ec))
      files.push_back(it->path());
  }
  if (ec) throw OutputError(dir.string(), "cannot list to sync: " + ec.message());
  // The fsyncs from a few threads at once: they wait for the disk, not the
  // CPU, and concurrent ones share the file system's journal commits and
  // cache flushes (half the time of one after the other; docs/performance.md,
  // "Durability"). Plain threads: a TBB worker blocked in fsync would idle a core.
  const std::size_t n_threads = std::min<std::size_t>(8, files.size() / 8);
  if (n_threads <= 1) {
    for (const fs::path& f : files) fsync_path(f, O_RDONLY);
  } else {
    std::atomic<std::size_t> next{0};
    std::mutex m;
    std::exception_ptr error;
    std::vector<std::thread> threads;
    for (std::size_t t = 0; t < n_threads; ++t)
      threads.emplace_back([&] {
        for (std::size_t k; (k = next.fetch_add(1)) < files.size();) {
          try {
            fsync_path(files[k], O_RDONLY);
          } catch (...) {
            std::lock_guard<std::mutex> lock(m);
            if (!error) error = std::current_exception();
            next.store(files.size());
          }
        }
      });
    for (std::thread& t : threads) t.join();
    if (error) std::rethrow_exception(error);
  }
  // The entries of each directory after its files' data, the deepest first.
  for (auto d = dirs.rbegin(); d != dirs.rend(); ++d) sync_dir(*d);
}

StagedFiles::~StagedFiles() {
  for (const auto& [tmp, target] : staged_) ::unlink(tmp.c_str());
}

void StagedFiles::add(const fs::path& path, const std::string& data) {
  std::error_code ec;
  if (path.has_parent_path()) fs::create_directories(path.parent_path(), ec);
  const fs::path tmp = path.parent_path() / temporary_name(path);
  write_temporary(tmp, path, data.data(), data.size(), Sync::full);
  staged_.emplace_back(tmp, path);
}

void StagedFiles::commit() {
  std::vector<fs::path> dirs;
  for (std::size_t i = 0; i < staged_.size(); ++i) {
    const auto& [tmp, target] = staged_[i];
    fault_point("staged-file-commit", target);
    if (::rename(tmp.c_str(), target.c_str()) != 0) {
      const int err = errno;
      staged_.erase(staged_.begin(), staged_.begin() + static_cast<std::ptrdiff_t>(i));  // those are in place
      throw OutputError(target.string(), std::string("cannot rename into place: ") + std::strerror(err));
    }
    const fs::path d = target.has_parent_path() ? target.parent_path() : fs::path(".");
    if (std::find(dirs.begin(), dirs.end(), d) == dirs.end()) dirs.push_back(d);
  }
  staged_.clear();
  for (const fs::path& d : dirs) sync_dir(d);
}

void commit_dir(const fs::path& staged, const fs::path& target, const fs::path& old, bool sync_contents) {
  const fs::path parent = target.has_parent_path() ? target.parent_path() : fs::path(".");
  if (sync_contents) sync_tree(staged);
  fault_point("commit-dir", target);
  if (::renameat2(AT_FDCWD, staged.c_str(), AT_FDCWD, target.c_str(), RENAME_NOREPLACE) == 0) {
    sync_dir(parent);
    return;
  }
  int err = errno;
  if (err == EEXIST) {
    if (::renameat2(AT_FDCWD, staged.c_str(), AT_FDCWD, target.c_str(), RENAME_EXCHANGE) == 0) {
      // `target` is the new output; the previous one is at `staged`.
      sync_dir(parent);
      fault_point("commit-dir-exchanged", target);
      std::error_code ec;
      fs::remove_all(staged, ec);
      return;
    }
    err = errno;
  }
  if (err != EINVAL && err != ENOSYS && err != EOPNOTSUPP)
    throw OutputError(target.string(), std::string("cannot rename into place: ") + std::strerror(err));
  // No renameat2 flags here (NFS): two renames, recovered by the next run if killed between them.
  std::error_code ec;
  fs::remove_all(old, ec);
  const bool had = fs::symlink_status(target, ec).type() != fs::file_type::not_found;
  if (had && ::rename(target.c_str(), old.c_str()) != 0)
    throw OutputError(target.string(), std::string("cannot rename aside: ") + std::strerror(errno));
  fault_point("commit-dir-aside", target);
  if (::rename(staged.c_str(), target.c_str()) != 0) {
    err = errno;
    if (had) ::rename(old.c_str(), target.c_str());
    throw OutputError(target.string(), std::string("cannot rename into place: ") + std::strerror(err));
  }
  sync_dir(parent);
  fs::remove_all(old, ec);
}

void check_output_file(const std::string& option, const std::string& file) {
  if (file == "-") return;
  const std::string what = option + " " + file;
  if (file.empty()) throw ConfigError(option + ": an empty file name (give a file, or - for stdout)");
  struct stat st {};
  if (::lstat(file.c_str(), &st) == 0) {
    if (S_ISLNK(st.st_mode))
      throw ConfigError(what + ": is a symbolic link (gtbuild replaces only regular files: give the file itself)");
    if (!S_ISREG(st.st_mode))
      throw ConfigError(what + ": not a regular file (" + file_kind(st.st_mode) +
                        "): gtbuild writes only regular files, or - for stdout");
  } else if (errno != ENOENT) {
    throw ConfigError(what + ": cannot stat: " + std::strerror(errno));
  }
  const fs::path p(file);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (::stat(dir.c_str(), &st) != 0 || !S_ISDIR(st.st_mode))
    throw ConfigError(what + ": the directory " + dir.string() + " does not exist (it is not created)");
}

void write_output_file(const std::string& option, const std::string& file, const std::string& data) {
  if (file == "-") {
    if (std::fwrite(data.data(), 1, data.size(), stdout) != data.size() || std::fflush(stdout) != 0)
      throw OutputError("stdout", std::string("write error: ") + std::strerror(errno));
    return;
  }
  check_output_file(option, file);  // again: it may have changed while the work ran
  atomic_write(fs::path(file), data.data(), data.size(), Sync::full, false);
}

std::string relative_id(const fs::path& path, const fs::path& base) {
  const fs::path rel = path.lexically_normal().lexically_relative(base.lexically_normal());
  const std::string s = rel.generic_string();
  return s.empty() ? "." : s;
}

}  // namespace gtbuild
