// Helpers of the bad-input and fault tests (issue 24, tests/app/test_fault_*.cpp):
// small datasets, a checksum of a sentinel tree that no run may change, real
// gtbuild processes started with test hooks (stopped, killed), and a small
// tmpfs for a full disk.
#pragma once

#include <signal.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "gtbuild/pipeline/manifest.hpp"
#include "test_support.hpp"

namespace gtbuild::test {

constexpr int kFaultW = 64, kFaultH = 48;

/// Sequence `seed`: an empty table, then `frames - 1` boxes at seed-dependent places.
inline std::vector<DepthImage> fault_scene(int seed, int frames = 3, int scale = 1) {
  const int w = kFaultW * scale, h = kFaultH * scale;
  std::vector<DepthImage> out{flat(w, h, 1.5f)};
  for (int k = 1; k < frames; ++k) {
    DepthImage d = out.back();
    const int u0 = scale * ((seed * 13 + k * 17) % (kFaultW - 24)), v0 = scale * ((seed * 7 + k * 11) % (kFaultH - 20));
    paint(d, u0, v0, u0 + scale * (16 + k), v0 + scale * 14, 1.5f - 0.05f * static_cast<float>(k));
    out.push_back(d);
  }
  return out;
}

/// Sequences DATA/<id> for each id.
inline void make_fault_dataset(const fs::path& root, const std::vector<std::string>& ids, int frames = 3,
                               int scale = 1) {
  int seed = 0;
  for (const std::string& id : ids) write_sequence(root / id, fault_scene(seed++, frames, scale));
}

/// The options every fault test builds with: small objects; kFaultSets also
/// without the progress line and summary (-q), kFaultSetsLoud with them.
inline const std::string kFaultSetsLoud = " --set GT.minConnectedComponentSize=20";
inline const std::string kFaultSets = kFaultSetsLoud + " -q";

/// Every entry below `dir` (not following links): "path type size hash", one a
/// line, sorted. Equal before and after a run: nothing there changed.
inline std::string tree_checksum(const fs::path& dir) {
  std::map<std::string, std::string> lines;
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(dir, ec))) return "(absent)";
  for (fs::recursive_directory_iterator it(dir, fs::directory_options::none, ec), end; !ec && it != end;
       it.increment(ec)) {
    const std::string rel = fs::relative(it->path(), dir).generic_string();
    struct stat st {};
    ::lstat(it->path().c_str(), &st);
    std::string kind = S_ISLNK(st.st_mode)    ? "link:" + fs::read_symlink(it->path()).string()
                       : S_ISDIR(st.st_mode)  ? "dir"
                       : S_ISREG(st.st_mode)  ? "file"
                       : S_ISFIFO(st.st_mode) ? "fifo"
                       : S_ISCHR(st.st_mode)  ? "chardev"
                                              : "other";
    std::string hash;
    if (S_ISREG(st.st_mode)) {
      const Bytes b = read_file(it->path());
      hash = content_hash(b.data(), b.size());
    }
    lines[rel] = rel + " " + kind + " " + std::to_string(S_ISREG(st.st_mode) ? st.st_size : 0) + " " + hash;
  }
  std::string out;
  for (const auto& [rel, line] : lines) out += line + "\n";
  return out;
}

/// A tree of files beside OUT that no run may touch: make(), then unchanged().
class Sentinel {
 public:
  explicit Sentinel(const fs::path& dir) : dir_(dir) {
    write_text(dir_ / "notes.txt", "a file that is not gtbuild's\n");
    write_text(dir_ / "depth" / "keep.txt", "recordings of days\n");
    write_sequence(dir_ / "recording", fault_scene(7, 2));
    before_ = tree_checksum(dir_);
  }
  const fs::path& path() const { return dir_; }
  /// The tree as it was (the message lists it on failure).
  std::string now() const { return tree_checksum(dir_); }
  const std::string& before() const { return before_; }

 private:
  fs::path dir_;
  std::string before_;
};

/// A gtbuild process started in the background (fork + exec), so that a test
/// can stop it at a hook, run something else meanwhile, and continue it.
class Child {
 public:
  /// `env`: "A=1 B=2"; `args`: a shell word list. Its output goes to `log`.
  Child(const std::string& env, const std::string& args, const fs::path& log) {
    pid_ = ::fork();
    if (pid_ == 0) {
      const std::string cmd =
          "exec env " + env + " '" + std::string(GTBUILD_BINARY) + "' " + args + " >'" + log.string() + "' 2>&1";
      ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  ~Child() {
    if (pid_ > 0 && !reaped_) {
      ::kill(pid_, SIGKILL);
      int st = 0;
      ::waitpid(pid_, &st, 0);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;

  /// Wait until it stopped (SIGSTOP at a hook): true, or it ended first / timed out: false.
  bool wait_stopped(std::chrono::seconds timeout = std::chrono::seconds(120)) {
    const auto until = std::chrono::steady_clock::now() + timeout;
    while (std::chrono::steady_clock::now() < until) {
      int st = 0;
      const pid_t r = ::waitpid(pid_, &st, WUNTRACED | WNOHANG);
      if (r == pid_) {
        if (WIFSTOPPED(st)) return true;
        reaped_ = true;
        status_ = st;
        return false;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
  }
  void resume() { ::kill(pid_, SIGCONT); }
  /// Wait for the end, continuing it whenever it stops again: the exit status, or -SIGNAL when killed.
  int wait() {
    if (!reaped_) {
      while (true) {
        int st = 0;
        if (::waitpid(pid_, &st, WUNTRACED) != pid_) return -1000;
        if (WIFSTOPPED(st)) {  // a hook met again (another point, another sequence): go on
          ::kill(pid_, SIGCONT);
          continue;
        }
        status_ = st;
        break;
      }
      reaped_ = true;
    }
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : WIFSIGNALED(status_) ? -WTERMSIG(status_) : -1000;
  }

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
  int status_ = 0;
};

/// Run gtbuild to its end with hook variables; the exit status (-SIGNAL when killed) and output.
inline RunResult run_gtbuild_killed(const std::string& env, const std::string& args, const fs::path& log) {
  Child c(env, args, log);
  RunResult r;
  r.status = c.wait();
  r.output = slurp(log);
  return r;
}

/// A small tmpfs at `dir` for a full disk (root only, as in CI). mounted()
/// false: mounting is impossible here (not root, no CAP_SYS_ADMIN); the tests
/// then inject ENOSPC instead and say so.
class SmallDisk {
 public:
  SmallDisk(const fs::path& dir, const std::string& size) : dir_(dir) {
    fs::create_directories(dir_);
    mounted_ = ::mount("tmpfs", dir_.c_str(), "tmpfs", 0, ("size=" + size).c_str()) == 0;
  }
  ~SmallDisk() {
    if (mounted_) ::umount2(dir_.c_str(), MNT_DETACH);
  }
  SmallDisk(const SmallDisk&) = delete;
  SmallDisk& operator=(const SmallDisk&) = delete;
  bool mounted() const { return mounted_; }
  const fs::path& path() const { return dir_; }

 private:
  fs::path dir_;
  bool mounted_ = false;
};

}  // namespace gtbuild::test
