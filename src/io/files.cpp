#include "gtbuild/files.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <string>
#include <thread>

#include "gtbuild/errors.hpp"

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

Bytes read_file(const fs::path& path) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer (a hang of the whole
  // build); it is refused below like every file that is not a regular one.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw InputError(path.string(), std::string("cannot open: ") + std::strerror(errno));
  Bytes out;
  struct Closer {
    int fd;
    ~Closer() { ::close(fd); }
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) throw InputError(path.string(), std::string("cannot stat: ") + std::strerror(errno));
  // A directory's "size" (lseek SEEK_END) can be 2^63: never trust it as a length.
  if (!S_ISREG(st.st_mode))
    throw InputError(path.string(), std::string("not a regular file (") + file_kind(st.st_mode) + ")");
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

void write_file_atomic(const fs::path& path, const void* data, std::size_t size) {
  std::error_code ec;
  if (path.has_parent_path()) fs::create_directories(path.parent_path(), ec);
  // Unique temporary name beside the target (same file system: rename is atomic).
  const fs::path tmp =
      path.parent_path() / (".tmp." + path.filename().string() + "." + std::to_string(::getpid()) + "." +
                            std::to_string(std::hash<std::thread::id>{}(std::this_thread::get_id())));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw std::runtime_error(path.string() + ": cannot create: " + std::strerror(errno));
  const auto* p = static_cast<const std::uint8_t*>(data);
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd, p + done, size - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      throw std::runtime_error(path.string() + ": write error: " + std::strerror(err));
    }
    done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error(path.string() + ": write error: " + std::strerror(err));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw std::runtime_error(path.string() + ": cannot rename into place: " + std::strerror(err));
  }
}

std::string relative_id(const fs::path& path, const fs::path& base) {
  const fs::path rel = path.lexically_normal().lexically_relative(base.lexically_normal());
  const std::string s = rel.generic_string();
  return s.empty() ? "." : s;
}

}  // namespace gtbuild
