// Whole-file reads and atomic writes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace gtbuild {

using Bytes = std::vector<std::uint8_t>;

/// The largest file read_file reads [bytes]: 1 GiB.
constexpr std::uintmax_t kMaxInputFileBytes = std::uintmax_t{1} << 30;

/// Read a whole regular file of at most kMaxInputFileBytes. Throws InputError
/// naming the file and the reason (the OS's, or the size).
Bytes read_file(const std::filesystem::path& path);
/// Every byte of a regular file, in pieces of at most 1 MiB, in order, to
/// `piece`: for files of any size (a ROS bag is hashed this way). The same
/// checks and messages as read_file, without its size limit.
void read_file_in_pieces(const std::filesystem::path& path,
                         const std::function<void(const std::uint8_t*, std::size_t)>& piece);
std::string read_text_file(const std::filesystem::path& path);

/// How durable a file is when write_file_atomic returns.
enum class Sync {
  /// Its data reaches the disk before it is renamed into place, and the rename
  /// too (fsync of the file, then of its directory): a power loss leaves the
  /// old or the new file, never an empty one. The default.
  full,
  /// The kernel starts writing the data back, nothing waits: for a file inside
  /// a staging directory, which sync_tree makes durable as a whole before the
  /// directory is committed (commit_dir).
  writeback,
};

/// Write `data` to a temporary file beside `path` (".tmp.<name>.<pid>.<thread>"),
/// then rename it over `path`: readers never see a half-written file under the
/// final name. Creates the parent directory. Throws OutputError naming the
/// file (disk full, I/O error): `path` is then as it was.
void write_file_atomic(const std::filesystem::path& path, const void* data, std::size_t size, Sync sync = Sync::full);
inline void write_file_atomic(const std::filesystem::path& path, const Bytes& data, Sync sync = Sync::full) {
  write_file_atomic(path, data.data(), data.size(), sync);
}
inline void write_file_atomic(const std::filesystem::path& path, const std::string& data, Sync sync = Sync::full) {
  write_file_atomic(path, data.data(), data.size(), sync);
}

/// Several files replaced together (the corpus files of a build): add() writes
/// each to a durable temporary beside its target, commit() renames them all
/// into place, one rename each, and syncs their directories. Destroyed before
/// commit() (an error while writing one of them), the set removes its
/// temporaries and every target stays as it was: a full disk never replaces a
/// complete file with a less complete one. Throws OutputError.
class StagedFiles {
 public:
  StagedFiles() = default;
  ~StagedFiles();
  StagedFiles(const StagedFiles&) = delete;
  StagedFiles& operator=(const StagedFiles&) = delete;
  void add(const std::filesystem::path& path, const std::string& data);
  void commit();

 private:
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> staged_;  ///< temporary, target
};

/// fsync `dir` (a rename or a new entry in it is then durable). Throws OutputError.
void sync_dir(const std::filesystem::path& dir);
/// fsync every regular file and directory below `dir`, and `dir`: a staging
/// directory before commit_dir. Throws OutputError.
void sync_tree(const std::filesystem::path& dir);

/// Put the complete directory `staged` in place of `target` (a sibling of it)
/// so that `target` is never absent: renameat2 RENAME_NOREPLACE when there is
/// none yet, else RENAME_EXCHANGE (one atomic swap) and the previous output,
/// now at `staged`, removed. On a file system without renameat2's flags (NFS)
/// the previous output is renamed to `old` first: a run killed between the two
/// renames leaves `target` absent and `old` complete, which
/// recover_leftovers() renames back. Syncs `staged`'s files and directories
/// first (sync_tree; `sync_contents` false: they are durable already, e.g. a
/// sweep point made of committed sequences) and the parent directory after.
/// Throws OutputError.
void commit_dir(const std::filesystem::path& staged, const std::filesystem::path& target,
                const std::filesystem::path& old, bool sync_contents = true);

/// An output-file argument such as `eval --json FILE`: "-" writes to stdout;
/// otherwise FILE must be a regular file or a new name in an existing
/// directory (a symbolic link, FIFO, device, socket or directory is refused,
/// and a missing directory is not created), and it is replaced atomically.
/// Throws ConfigError "<option> FILE: <reason>" (exit 2) for such a name and
/// OutputError when writing fails.
void write_output_file(const std::string& option, const std::string& file, const std::string& data);
/// The checks of write_output_file without writing (before the work that makes the data).
void check_output_file(const std::string& option, const std::string& file);

/// Test hooks, read from the environment by the write path only (the fault
/// tests of tests/app/test_fault_*.cpp; docs/nightly.md):
/// GTBUILD_TEST_KILL_AT="<point>" or "<point>@<text>" kills the process
/// (SIGKILL) when it reaches `point` for a path that contains <text>;
/// GTBUILD_TEST_STOP_AT the same with SIGSTOP (it stays, holding its locks,
/// until continued);
/// GTBUILD_TEST_ENOSPC="<text>" makes every file write whose path contains
/// <text> fail with ENOSPC, as on a full disk.
void fault_point(const char* point, const std::filesystem::path& path);

/// `path` relative to `base` with '/' separators ("." when equal).
std::string relative_id(const std::filesystem::path& path, const std::filesystem::path& base);

}  // namespace gtbuild
